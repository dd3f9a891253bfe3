"""Process entry points: the teleimpedance CLI, the FastAPI REST API and the Zenoh bus glue."""
