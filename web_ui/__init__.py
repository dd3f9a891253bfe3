"""The viser browser console."""
