"""The REST API (real uvicorn in a ``serve --headless --no-engine`` process) attached to the
shared engine: round trips through the bus, one validation schema, auth and loopback rules."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator

import httpx
import pytest
from server_helpers import ROOT, ConsoleProc, EngineProc, start_serve, stop_proc, wait_http


def _attach(engine: EngineProc, *extra: str) -> ConsoleProc:
    c = start_serve(
        "--no-engine", "--instance", engine.instance,
        "--connect", f"tcp/127.0.0.1:{engine.port}", *extra,
    )  # fmt: skip
    wait_http(c.url + "/api/health")
    return c


@pytest.fixture(scope="module")
def api(engine: EngineProc) -> Iterator[ConsoleProc]:
    c = _attach(engine)
    yield c
    assert stop_proc(c.proc) == 0


def test_health_reports_timing(api: ConsoleProc, engine: EngineProc) -> None:
    body = httpx.get(api.url + "/api/health").json()
    assert body["status"] == "ok" and body["engine_alive"]
    assert body["instance"] == engine.instance
    assert body["timing"]["rtf"] > 0 and "lateness_p99_ms" in body["timing"]


def test_put_emg_changes_the_published_state(api: ConsoleProc, fresh: EngineProc) -> None:
    r = httpx.put(api.url + "/api/emg", json={"fds": 0.42, "edc": 0.17, "source": "synthetic"})
    assert r.status_code == 200, r.text
    assert r.json()["accepted"]
    s = fresh.client.wait_state(lambda s: s["emg"]["slider"] == [0.42, 0.17])
    assert s is not None
    r = httpx.put(api.url + "/api/emg", json={"fds": 0.8, "edc": 0.3})
    assert r.status_code == 200
    s = fresh.client.wait_state(lambda s: s["emg"]["source"] == "external", timeout=1.0)
    assert s is not None and s["emg"]["fds"] == pytest.approx(0.8)


def test_get_state_matches_zenoh_state(api: ConsoleProc, engine: EngineProc) -> None:
    z = engine.client.state()
    rest = httpx.get(api.url + "/api/state").json()
    assert rest["schema"] == z["schema"] and rest["instance"] == z["instance"]
    assert abs(rest["seq"] - z["seq"]) <= 20  # both are the newest message, <= 0.2 s apart
    assert set(rest) == set(z)
    assert set(rest["controller"]) == set(z["controller"])
    assert rest["object"]["name"] == z["object"]["name"]


@pytest.mark.parametrize(
    ("method", "route", "body", "loc"),
    [
        ("PUT", "/api/emg", {"fds": 2.0, "edc": 0.0}, ["body", "fds"]),
        ("PUT", "/api/emg", {"fds": 0.5, "edc": 0.0, "extra": 1}, ["body", "extra"]),
        ("PUT", "/api/controller", {"mode": "ludicrous"}, ["body", "mode"]),
        ("POST", "/api/disturbances", {"kind": "mass", "add": -1}, ["body", "add"]),
        ("POST", "/api/disturbances", {"kind": "meteor"}, ["body", "kind"]),
        ("POST", "/api/scenario", {"object": "anvil"}, ["body", "object"]),
        ("POST", "/api/arm", {"segment": "lift", "params": {"height": 1.0}}, ["body", "params"]),
        ("POST", "/api/reset", {"hard": True}, ["body", "hard"]),
    ],
)
def test_bad_input_is_422_naming_the_field(
    api: ConsoleProc, engine: EngineProc, method: str, route: str, body: dict, loc: list[str]
) -> None:
    r = httpx.request(method, api.url + route, json=body)
    assert r.status_code == 422, r.text
    detail = r.json()["detail"][0]
    assert detail["loc"] == loc and detail["msg"]
    assert engine.proc.poll() is None


def test_engine_side_rejection_is_422(api: ConsoleProc, engine: EngineProc) -> None:
    r = httpx.put(api.url + "/api/controller", json={"params": {"warp_factor": 9.0}})
    assert r.status_code == 422
    assert "warp_factor" in r.json()["detail"][0]["msg"]


def test_routes_round_trip(api: ConsoleProc, fresh: EngineProc) -> None:
    sc = httpx.get(api.url + "/api/scenarios").json()
    assert "mug" in sc["objects"] and "pick_and_place" in sc["protocols"]
    info = httpx.get(api.url + "/api/info").json()
    assert "xml" not in info["model"] and info["keys"]["state"].endswith("/state")
    assert "xml" in httpx.get(api.url + "/api/info", params={"xml": True}).json()["model"]
    r = httpx.post(api.url + "/api/arm", json={"segment": "lift", "params": {"height": 0.05}})
    assert r.status_code == 200, r.text
    assert fresh.client.wait_state(lambda s: s["arm"]["segment"] == "lift") is not None
    r = httpx.put(api.url + "/api/controller", json={"mode": "stiff", "haptics": "half"})
    assert r.status_code == 200
    assert fresh.client.wait_state(lambda s: s["controller"]["mode"] == "stiff") is not None
    r = httpx.post(api.url + "/api/disturbances", json={"kind": "mass", "add": 0.1})
    assert r.status_code == 200
    assert httpx.post(api.url + "/api/reset").status_code == 200
    spec = httpx.get(api.url + "/openapi.json").json()
    for route in [
        "/api/health",
        "/api/state",
        "/api/emg",
        "/api/controller",
        "/api/disturbances",
        "/api/scenarios",
        "/api/scenario",
        "/api/arm",
        "/api/reset",
        "/api/info",
    ]:
        assert route in spec["paths"], route
    assert "requestBody" in spec["paths"]["/api/emg"]["put"]


def test_token_guards_mutating_routes(engine: EngineProc) -> None:
    c = _attach(engine, "--token", "s3cret")
    try:
        assert httpx.get(c.url + "/api/health").status_code == 200
        body = {"fds": 0.0, "edc": 0.0, "source": "synthetic"}
        assert httpx.put(c.url + "/api/emg", json=body).status_code == 401
        bad = {"Authorization": "Bearer nope"}
        assert httpx.put(c.url + "/api/emg", json=body, headers=bad).status_code == 401
        good = {"Authorization": "Bearer s3cret"}
        assert httpx.put(c.url + "/api/emg", json=body, headers=good).status_code == 200
    finally:
        stop_proc(c.proc)


def test_non_loopback_bind_needs_allow_remote() -> None:
    r = subprocess.run(
        [sys.executable, "-m", "launcher.supervisor", "--headless", "--no-engine",
         "--host", "0.0.0.0", "--port", "1"],
        cwd=ROOT, capture_output=True, text=True, timeout=30,
    )  # fmt: skip
    assert r.returncode == 2 and "--allow-remote" in r.stderr
