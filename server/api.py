"""REST API of the console process: a Zenoh client of one engine (docs/api.md).

Routes (OpenAPI at ``/docs``)::

    GET  /api/health        engine liveliness, state age, timing (503 while the engine is down)
    GET  /api/state         newest ``state`` message
    GET  /api/info          engine info (hand, controller, model, keys); ``?xml=true`` adds the
                            MJCF, ``?schemas=true`` the message schemas
    GET  /api/schema        JSON Schema of every message (state, info, events, commands)
    GET  /api/scenarios     objects and arm protocols
    PUT  /api/emg           = cmd/emg
    PUT  /api/controller    = cmd/controller
    POST /api/disturbances  = cmd/disturbance
    POST /api/scenario      = cmd/scenario
    POST /api/arm           = cmd/arm
    POST /api/reset         = cmd/reset
    PUT  /api/intent        = cmd/intent

Mutating routes validate the body with the same schema as the Zenoh commands
(``server/commands.py``; 422 names the field and its range), send it with an ``id``, and wait
for the engine's ``accepted``/``rejected`` event (422 if the engine rejects it, 504 if it does
not answer). With a token configured, mutating routes need ``Authorization: Bearer <token>``.
"""

from __future__ import annotations

import secrets
import threading
import time
import uuid
from typing import Any

from fastapi import Depends, FastAPI, HTTPException, Request
from fastapi.responses import JSONResponse

from server.bus import BusClient
from server.commands import CommandError, command_schema, parse_command
from server.messages import message_schemas

#: How long a mutating route waits for the engine's verdict [s].
ACK_TIMEOUT = 2.0
#: State older than this [s] counts as "engine down" for /api/health.
STALE_STATE_S = 0.5


class Acks:
    """Waits for ``accepted``/``rejected`` events by command id (fed by the bus callback)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._waiting: dict[str, tuple[threading.Event, list[dict[str, Any]]]] = {}

    def on_event(self, event: dict[str, Any]) -> None:
        if event.get("type") not in ("accepted", "rejected"):
            return
        ident = event.get("id")
        with self._lock:
            slot = self._waiting.get(ident) if isinstance(ident, str) else None
        if slot is not None:
            slot[1].append(event)
            slot[0].set()

    def expect(self, ident: str) -> None:
        with self._lock:
            self._waiting[ident] = (threading.Event(), [])

    def wait(self, ident: str, timeout: float) -> dict[str, Any] | None:
        with self._lock:
            ev, box = self._waiting[ident]
        ev.wait(timeout)
        with self._lock:
            self._waiting.pop(ident, None)
        return box[0] if box else None


def _detail(command: str, field: str, reason: str) -> list[dict[str, Any]]:
    loc = ["body", *field.split(".")] if field else ["body"]
    return [{"loc": loc, "msg": reason, "type": "value_error", "command": command}]


def create_app(client: BusClient, acks: Acks, token: str | None = None) -> FastAPI:
    """The FastAPI app over `client`; `acks` must receive the client's events."""
    app = FastAPI(
        title="Teleimpedance & Haptics Console",
        version="1",
        description="REST edge of the engine's Zenoh bus (docs/api.md, docs/protocol.md).",
    )

    def authorize(request: Request) -> None:
        if token is None:
            return
        got = request.headers.get("authorization", "")
        if not secrets.compare_digest(got, f"Bearer {token}"):
            raise HTTPException(401, "missing or wrong bearer token")

    def send(command: str, body: bytes) -> JSONResponse:
        try:
            data = parse_command(command, body)
        except CommandError as err:
            return JSONResponse({"detail": _detail(command, err.field, err.reason)}, 422)
        if not client.engine_alive:
            raise HTTPException(503, "engine down")
        ident = data.id or uuid.uuid4().hex[:16]
        payload = data.model_dump(mode="json", exclude_none=True)
        if command == "disturbance":
            payload = payload["disturbance"]
            payload.pop("id", None)
        payload["id"] = ident
        acks.expect(ident)
        client.put(command, payload)
        verdict = acks.wait(ident, ACK_TIMEOUT)
        if verdict is None:
            raise HTTPException(504, "the engine did not answer in time")
        if verdict["type"] == "rejected":
            detail = _detail(command, verdict.get("field", ""), verdict.get("reason", ""))
            return JSONResponse({"detail": detail}, 422)
        return JSONResponse({"accepted": True, "id": ident, "command": command})

    def body_schema(command: str) -> dict[str, Any]:
        return {
            "requestBody": {
                "required": command != "reset",
                "content": {"application/json": {"schema": command_schema(command)}},
            }
        }

    @app.get("/api/health")
    def health() -> JSONResponse:
        got = client.latest("state")
        age = None if got is None else time.monotonic() - got[0]
        ok = client.engine_alive and age is not None and age < STALE_STATE_S
        body = {
            "status": "ok" if ok else "engine down",
            "engine_alive": client.engine_alive,
            "instance": client.keys.instance,
            "state_age_s": None if age is None else round(age, 4),
            "timing": got[1].get("timing") if got else None,
            "t": got[1].get("t") if got else None,
        }
        return JSONResponse(body, 200 if ok else 503)

    @app.get("/api/state")
    def state() -> JSONResponse:
        got = client.latest("state")
        if got is None:
            raise HTTPException(503, "no state received from the engine yet")
        return JSONResponse(got[1])

    @app.get("/api/info")
    def info(xml: bool = False, schemas: bool = False) -> JSONResponse:
        msg = client.info(timeout=ACK_TIMEOUT)
        if msg is None:
            raise HTTPException(503, "engine down")
        if not xml:
            msg.get("model", {}).pop("xml", None)
        if not schemas:
            msg.pop("schemas", None)
        return JSONResponse(msg)

    @app.get("/api/schema")
    def schema() -> JSONResponse:
        """JSON Schema of every message (server/messages.py), schema version included."""
        return JSONResponse(message_schemas())

    @app.get("/api/scenarios")
    def scenarios() -> JSONResponse:
        msg = client.info(timeout=ACK_TIMEOUT)
        if msg is None:
            raise HTTPException(503, "engine down")
        return JSONResponse(
            {
                "objects": msg["objects"],
                "protocols": msg["protocols"],
                "current": {"object": msg["model"]["object"]},
            }
        )

    auth = [Depends(authorize)]

    @app.put("/api/emg", dependencies=auth, openapi_extra=body_schema("emg"))
    async def put_emg(request: Request) -> JSONResponse:
        return await _run(send, "emg", await request.body())

    @app.put("/api/controller", dependencies=auth, openapi_extra=body_schema("controller"))
    async def put_controller(request: Request) -> JSONResponse:
        return await _run(send, "controller", await request.body())

    @app.post("/api/disturbances", dependencies=auth, openapi_extra=body_schema("disturbance"))
    async def post_disturbance(request: Request) -> JSONResponse:
        return await _run(send, "disturbance", await request.body())

    @app.post("/api/scenario", dependencies=auth, openapi_extra=body_schema("scenario"))
    async def post_scenario(request: Request) -> JSONResponse:
        return await _run(send, "scenario", await request.body())

    @app.post("/api/arm", dependencies=auth, openapi_extra=body_schema("arm"))
    async def post_arm(request: Request) -> JSONResponse:
        return await _run(send, "arm", await request.body())

    @app.post("/api/reset", dependencies=auth, openapi_extra=body_schema("reset"))
    async def post_reset(request: Request) -> JSONResponse:
        return await _run(send, "reset", await request.body())

    @app.put("/api/intent", dependencies=auth, openapi_extra=body_schema("intent"))
    async def put_intent(request: Request) -> JSONResponse:
        return await _run(send, "intent", await request.body())

    return app


async def _run(fn: Any, *args: Any) -> Any:
    """Run the blocking `fn` (it waits for the engine's verdict) in the thread pool."""
    from starlette.concurrency import run_in_threadpool

    return await run_in_threadpool(fn, *args)
