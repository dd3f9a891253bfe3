"""Bad input through the real interfaces (issue 13): the exact inputs of an outside fuzz run,
sent over REST (a real uvicorn in ``serve --headless --no-engine``) and over Zenoh (a second
session), against the shared engine subprocess. Each test asserts the reply, the event and
that the engine keeps its PID and keeps ticking."""

from __future__ import annotations

import shutil
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest
from server_helpers import (
    ConsoleProc,
    EngineProc,
    start_serve,
    stop_proc,
    wait_event,
    wait_http,
)

from wire.protocol import MAX_COMMAND_BYTES


def _attach(engine: EngineProc, *extra: str) -> ConsoleProc:
    c = start_serve(
        "--no-engine", "--instance", engine.instance,
        "--connect", f"tcp/127.0.0.1:{engine.port}", *extra,
    )  # fmt: skip
    try:
        wait_http(c.url + "/api/health")
    except BaseException:  # a console that never came up must not outlive the test
        stop_proc(c.proc)
        raise
    return c


@pytest.fixture(scope="module")
def api(engine: EngineProc) -> Iterator[ConsoleProc]:
    c = _attach(engine)
    yield c
    assert stop_proc(c.proc) == 0


def _same_engine_ticking(engine: EngineProc) -> None:
    """The engine process is the one started by the fixture (same PID) and still ticks."""
    assert engine.proc.poll() is None, "the engine died"
    info = engine.client.info()
    assert info is not None and info["pid"] == engine.proc.pid
    s0 = engine.client.state()
    time.sleep(0.15)
    s1 = engine.client.state()
    assert s0 is not None and s1 is not None and s1["seq"] > s0["seq"]
    assert not any(e["type"] in ("engine_error", "engine_started") for e in engine.client.events)


def _detail(r: httpx.Response) -> dict[str, Any]:
    assert r.status_code == 422, r.text
    return r.json()["detail"][0]


# ---------------------------------------------------------------- 1: stamps overflow pacing
def test_huge_stamp_over_rest_is_422_and_the_engine_lives(
    api: ConsoleProc, fresh: EngineProc
) -> None:
    r = httpx.put(api.url + "/api/emg", json={"fds": 0.5, "edc": 0.5, "stamp": 1e308})
    d = _detail(r)
    assert d["loc"] == ["body", "stamp"] and "allowed [0.0, 1000000000.0]" in d["msg"]
    _same_engine_ticking(fresh)


def test_huge_stamp_over_zenoh_is_rejected_with_its_id(fresh: EngineProc) -> None:
    c = fresh.client
    c.put("emg", {"fs": 2000, "fds": [0.1] * 20, "edc": [0.1] * 20, "stamp": -1e308, "id": "st-1"})
    c.put("emg", {"fds": 0.5, "edc": 0.5, "stamp": 1e308, "id": "st-2"})
    for ident in ("st-1", "st-2"):
        ev = wait_event(c, lambda e, i=ident: e.get("id") == i)
        assert ev is not None and ev["type"] == "rejected", ev
        assert ev["field"] == "stamp" and "allowed [0.0, 1000000000.0]" in ev["reason"]
    _same_engine_ticking(fresh)


def test_stamps_at_the_ends_of_their_range_are_accepted(fresh: EngineProc) -> None:
    """A stamp of 0 (latency = uptime of the host) and of 1e9 s (negative latency) reach the
    latency histograms; they land in its end bins."""
    c = fresh.client
    n0 = c.state()["timing"].get("emg_latency_n", 0)
    for ident, stamp in (("st-lo", 0.0), ("st-hi", 1e9)):
        c.put("emg", {"fds": 0.2, "edc": 0.1, "stamp": stamp, "id": ident})
        ev = wait_event(c, lambda e, i=ident: e.get("id") == i)
        assert ev is not None and ev["type"] == "accepted", ev
    s = c.wait_state(lambda s: s["timing"].get("emg_latency_n", 0) >= n0 + 2, timeout=3)
    assert s is not None
    _same_engine_ticking(fresh)


# ---------------------------------------------------------------- 2: reused command ids
def test_concurrent_duplicate_ids_are_409_or_acknowledged_never_5xx(
    api: ConsoleProc, fresh: EngineProc
) -> None:
    codes: list[int] = []
    lock = threading.Lock()
    requests = [
        ("PUT", "/api/emg", {"fds": 0.1, "edc": 0.1, "id": "dup"}),
        ("POST", "/api/reset", {"id": "dup-r"}),
        ("POST", "/api/arm", {"segment": "hold", "params": {"duration": 0.1}, "id": "dup-a"}),
    ]

    def worker(method: str, route: str, body: dict[str, Any]) -> None:
        with httpx.Client(timeout=10.0) as h:
            for _ in range(10):
                code = h.request(method, api.url + route, json=body).status_code
                with lock:
                    codes.append(code)

    threads = [threading.Thread(target=worker, args=requests[i % 3]) for i in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(codes) == 80
    assert set(codes) <= {200, 409}, sorted(set(codes))
    assert codes.count(200) >= 3  # each id got through at least once
    # sequential reuse of an id that is no longer waiting is fine
    for _ in range(3):
        r = httpx.put(api.url + "/api/emg", json={"fds": 0.1, "edc": 0.1, "id": "dup"})
        assert r.status_code == 200 and r.json() == {
            "accepted": True,
            "id": "dup",
            "command": "emg",
        }
    r = httpx.put(api.url + "/api/emg", json={"fds": 0.0, "edc": 0.0, "source": "synthetic"})
    assert r.status_code == 200
    _same_engine_ticking(fresh)


# ---------------------------------------------------------------- 3: non-ASCII bearer
def test_non_ascii_bearer_token_is_401(engine: EngineProc) -> None:
    c = _attach(engine, "--token", "s3cret")
    try:
        body = {"fds": 0.0, "edc": 0.0, "source": "synthetic"}
        for value in (b"Bearer \xe9", b"Bearer s3cr\xe9t", b"Bearer s3cret\xff"):
            r = httpx.put(c.url + "/api/emg", json=body, headers={"Authorization": value})
            assert r.status_code == 401, (value, r.text)
            assert r.json() == {"detail": "missing or wrong bearer token"}
        r = httpx.put(c.url + "/api/emg", json=body, headers={"Authorization": "Bearer s3cret"})
        assert r.status_code == 200
    finally:
        assert stop_proc(c.proc) == 0
    _same_engine_ticking(engine)


# ---------------------------------------------------------------- 4: rejected ids over Zenoh
def test_rejected_zenoh_command_carries_its_id(fresh: EngineProc) -> None:
    c = fresh.client
    c.put("disturbance", b'{"kind":"force","magnitude":10000.5,"id":"beyond-z"}')
    c.put("controller", b'{"mode":"warp","id":"warp-z"}')
    c.put("controller", b'{"mode":"warp","id":"bad id with spaces"}')
    ev = wait_event(c, lambda e: e.get("id") == "beyond-z")
    assert ev is not None and ev["type"] == "rejected" and ev["field"] == "magnitude"
    assert "allowed [0.0, 10000.0]" in ev["reason"]
    ev = wait_event(c, lambda e: e.get("id") == "warp-z")
    assert ev is not None and ev["type"] == "rejected" and ev["field"] == "mode"
    # a malformed id is not echoed: the rejection names the id field instead
    ev = wait_event(c, lambda e: e["type"] == "rejected" and e["field"] == "id")
    assert ev is not None and ev["id"] is None
    _same_engine_ticking(fresh)


# ---------------------------------------------------------------- 5: directions
@pytest.mark.parametrize(
    ("direction", "field", "msg"),
    [
        ([1e200, 0, 0], "direction.0", "allowed [-1000000.0, 1000000.0]"),
        ([0, 0, 0], "direction", "norm in [1e-06, 1e+06], got 0"),
        ([1e-300, 0, 0], "direction", "norm in [1e-06, 1e+06]"),
        ([1e6, 1e6, 0], "direction", "norm in [1e-06, 1e+06], got 1.41421e+06"),
    ],
)
def test_unusable_force_direction_is_rejected_naming_it(
    api: ConsoleProc, fresh: EngineProc, direction: list[float], field: str, msg: str
) -> None:
    body = {"kind": "force", "magnitude": 10000, "direction": direction, "duration": 1}
    d = _detail(httpx.post(api.url + "/api/disturbances", json=body))
    assert d["loc"] == ["body", *field.split(".")] and msg in d["msg"], d
    fresh.client.put("disturbance", {**body, "id": "dir-z"})
    ev = wait_event(fresh.client, lambda e: e.get("id") == "dir-z")
    assert ev is not None and ev["type"] == "rejected" and ev["field"] == field
    assert fresh.client.state()["disturbances"]["force"] is None
    _same_engine_ticking(fresh)


def test_accepted_force_is_applied_along_its_direction(api: ConsoleProc, fresh: EngineProc) -> None:
    body = {"kind": "force", "magnitude": 2.0, "direction": [0, 3e5, 4e5], "duration": 1.0}
    r = httpx.post(api.url + "/api/disturbances", json=body)
    assert r.status_code == 200, r.text
    s = fresh.client.wait_state(lambda s: s["disturbances"]["force"] is not None)
    assert s is not None
    assert s["disturbances"]["force"] == pytest.approx([0.0, 1.2, 1.6], abs=1e-6)
    ev = wait_event(fresh.client, lambda e: e["type"] == "disturbance" and e.get("kind") == "force")
    assert ev is not None and ev["magnitude"] == 2.0
    assert np.linalg.norm(s["disturbances"]["force"]) == pytest.approx(ev["magnitude"])


# ---------------------------------------------------------------- bodies: required, size
@pytest.mark.parametrize(
    ("method", "route"), [("PUT", "/api/controller"), ("POST", "/api/scenario")]
)
def test_missing_required_body_is_422(
    api: ConsoleProc, engine: EngineProc, method: str, route: str
) -> None:
    d = _detail(httpx.request(method, api.url + route))
    assert d["loc"] == ["body"] and "required" in d["msg"]


def test_reset_needs_no_body(api: ConsoleProc, fresh: EngineProc) -> None:
    assert httpx.post(api.url + "/api/reset").status_code == 200


def test_oversized_body_is_413_without_reading_it(api: ConsoleProc, engine: EngineProc) -> None:
    big = b'{"fds": 0.1, "edc": 0.1, "pad": "' + b"x" * (10 * 2**20) + b'"}'
    r = httpx.put(api.url + "/api/emg", content=big, headers={"content-type": "application/json"})
    assert r.status_code == 413 and str(MAX_COMMAND_BYTES) in r.json()["detail"]

    def chunks() -> Iterator[bytes]:  # no Content-Length: refused while it streams in
        for _ in range(200):
            yield b"x" * 65536

    r = httpx.put(api.url + "/api/emg", content=chunks(), timeout=30.0)
    assert r.status_code == 413
    ok = b'{"fds": 0.1, "edc": 0.1, "source": "synthetic"}'
    assert httpx.put(api.url + "/api/emg", content=ok).status_code == 200
    _same_engine_ticking(engine)


# ---------------------------------------------------------------- 7: the OpenAPI document
def _refs(node: Any) -> Iterator[str]:
    if isinstance(node, dict):
        for k, v in node.items():
            if k == "$ref" and isinstance(v, str):
                yield v
            else:
                yield from _refs(v)
    elif isinstance(node, list):
        for v in node:
            yield from _refs(v)


def _resolve(doc: dict[str, Any], ref: str) -> Any:
    assert ref.startswith("#/"), f"external or relative $ref {ref}"
    node: Any = doc
    for part in ref[2:].split("/"):
        part = part.replace("~1", "/").replace("~0", "~")
        assert isinstance(node, dict) and part in node, f"unresolved $ref {ref}"
        node = node[part]
    return node


def test_openapi_document_is_valid_and_complete(api: ConsoleProc) -> None:
    from openapi_spec_validator import validate

    doc = httpx.get(api.url + "/openapi.json").json()
    validate(doc)
    refs = set(_refs(doc))
    assert (
        "#/components/schemas/ForceDisturbance" in refs
        and "#/components/schemas/HapticGains" in refs
    )
    for ref in refs:
        _resolve(doc, ref)
    for path, ops in doc["paths"].items():
        for method, op in ops.items():
            codes = set(op["responses"])
            where = f"{method.upper()} {path}"
            assert "200" in codes, where
            schema = op["responses"]["200"]["content"]["application/json"]["schema"]
            assert schema.get("$ref"), f"{where}: no response model"
            assert any(c.startswith("5") for c in codes), f"{where}: no 5xx declared"
            if method != "get":
                assert {"401", "409", "413", "422", "503", "504"} <= codes, where
                assert op["requestBody"]["required"] is (path != "/api/reset"), where
                assert op["requestBody"]["content"]["application/json"]["schema"], where
    assert "422" in doc["paths"]["/api/info"]["get"]["responses"]


@pytest.mark.slow
def test_schemathesis_finds_no_server_error_and_no_schema_violation(
    api: ConsoleProc, fresh: EngineProc, tmp_path: Path
) -> None:
    """A bounded schemathesis run (positive and negative data, <= 40 examples per operation)
    against the REST API on loopback: no 5xx, every status and body as declared. Bounded by
    the examples, not by ``--max-time`` (a time budget makes schemathesis repeat fuzzing until
    it is spent: always 40 s, whatever the examples)."""
    exe = shutil.which("schemathesis", path=str(Path(sys.executable).parent))
    assert exe is not None, "schemathesis is a test dependency (pyproject [test])"
    checks = "not_a_server_error,status_code_conformance,content_type_conformance,"
    checks += "response_schema_conformance,negative_data_rejection"
    r = subprocess.run(
        [exe, "run", api.url + "/openapi.json", "--checks", checks, "--max-examples", "40",
         "--workers", "1", "--seed", "13", "--phases", "examples,coverage,fuzzing",
         "--request-timeout", "5", "--no-color",
         "--generation-database", "none", "--warnings", "off"],
        cwd=tmp_path, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    print(r.stdout[-4000:])
    assert r.returncode == 0, r.stdout[-6000:] + r.stderr[-2000:]
    _same_engine_ticking(fresh)
    # the fuzzed commands leave the shared engine in some state: hand it back
    assert httpx.post(api.url + "/api/scenario", json={"object": "mug"}).status_code == 200
    assert httpx.post(api.url + "/api/reset").status_code == 200


def test_engine_side_rejection_during_a_flood_is_422_not_504(
    api: ConsoleProc, fresh: EngineProc
) -> None:
    """Rejections beyond 50/s were all suppressed, also the one a REST request waited for
    (504). Anonymous ones still are; one with an id is always published."""
    c = fresh.client
    for _ in range(400):
        c.put("controller", b'{"mode": "warp"}')
    r = httpx.put(api.url + "/api/controller", json={"params": {"warp_factor": 9.0}})
    assert r.status_code == 422, r.text
    assert "warp_factor" in r.json()["detail"][0]["msg"]
    ev = wait_event(c, lambda e: e["type"] == "rejected" and e["suppressed"] > 0, timeout=5)
    assert ev is not None, "anonymous rejections beyond 50/s are suppressed"
    _same_engine_ticking(fresh)


# ---------------------------------------------------------------------- real time under load
def _block(n: int = 400, **extra: Any) -> dict[str, Any]:
    return {"fs": 2000, "fds": [0.01] * n, "edc": [0.02] * n, **extra}


def test_raw_blocks_take_the_fast_path_and_bad_ones_are_named(fresh: EngineProc) -> None:
    """Plainly valid blocks go straight to numpy (server/emg_block.py); anything else is
    validated by the schema, which names the sample and the range."""
    c = fresh.client
    c.put("emg", _block(id="blk-ok", stamp=time.perf_counter()))
    ok = wait_event(c, lambda e: e.get("id") == "blk-ok")
    assert ok is not None and ok["type"] == "accepted" and ok["command"] == "emg"
    bad = _block(id="blk-bad")
    bad["fds"][2] = 11.0
    c.put("emg", bad)
    rej = wait_event(c, lambda e: e.get("id") == "blk-bad")
    assert rej is not None and rej["type"] == "rejected"
    assert rej["field"] == "fds.2" and "allowed [-10.0, 10.0]" in rej["reason"]
    c.put("emg", b'{"fs": 2000, "fds": [true], "edc": [0.5], "id": "blk-bool"}')
    rej = wait_event(c, lambda e: e.get("id") == "blk-bool")
    assert rej is not None and rej["type"] == "rejected" and rej["field"] == "fds.0"
    s = c.wait_state(lambda s: s["emg"]["source"] == "external")
    assert s is not None
    _same_engine_ticking(fresh)


def test_timing_splits_the_tick_and_counts_the_intake(fresh: EngineProc) -> None:
    c = fresh.client
    for _ in range(200):
        c.put("emg", _block())
        time.sleep(0.002)
    s = c.wait_state(
        lambda s: s["timing"].get("loop", {}).get("intake", {}).get("cpu_mean_us", 0) > 0
    )
    assert s is not None, "blocks were handled without intake CPU time"
    loop = s["timing"]["loop"]
    for part in ("intake", "tick", "publish"):
        assert set(loop[part]) >= {"mean_us", "p50_us", "p99_us", "max_us"}
        assert 0 <= loop[part]["p50_us"] <= loop[part]["p99_us"] <= loop[part]["max_us"]
    if sys.platform.startswith("linux"):
        assert 0 < loop["cpu"] and loop["runqueue_ms_per_s"] >= 0
