"""A recorded session across engine lives: its part files, their recovery and the index.

Under ``teleimpedance serve --record FILE.mcap`` every engine life writes one part:
``FILE.mcap``, then ``FILE-r1.mcap``, ``FILE-r2.mcap``, ... (launcher/supervisor.py). A part
left by a killed engine has no summary (the ``mcap`` package's default reader and the
``mcap`` CLI refuse it); :func:`recover` rewrites it, keeping every complete record, as a
finalised MCAP. When a new part starts, :func:`begin_part` recovers the earlier parts,
measures the gap between the previous part's last message and now, and rewrites the index
``FILE.session.json``::

    {"schema": 1, "session": "FILE",
     "parts": [{"file": "FILE.mcap", "life": 0, "messages": 8123,
                "first_log_ns": ..., "last_log_ns": ..., "recovered": true}, ...],
     "gaps": [{"after": "FILE.mcap", "before": "FILE-r1.mcap",
               "from_ns": ..., "to_ns": ..., "gap_s": 1.7}]}

Log times are wall-clock ns (server/recording.py).
"""

from __future__ import annotations

import json
import os
import re
import time
from pathlib import Path
from typing import Any

from mcap.reader import make_reader
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from wire.protocol import SCHEMA

_PART = re.compile(r"^(?P<stem>.+)-r(?P<n>[0-9]+)$")
#: A part not written for this long [s] belongs to no live recorder (they flush every 0.5 s).
LIVE_S = 3.0


def part_of(path: str | Path) -> tuple[Path, int]:
    """(first part ``FILE.mcap``, life number) of any part path (``FILE-r2.mcap`` -> 2)."""
    p = Path(path)
    m = _PART.match(p.stem)
    if m is None:
        return p, 0
    return p.with_name(m["stem"] + p.suffix), int(m["n"])


def part_path(first: Path, life: int) -> Path:
    """Path of part `life` of the session whose first part is `first`."""
    return first if life == 0 else first.with_name(f"{first.stem}-r{life}{first.suffix}")


def index_path(path: str | Path) -> Path:
    first, _ = part_of(path)
    return first.with_name(first.stem + ".session.json")


def session_parts(path: str | Path) -> list[Path]:
    """Existing parts of the session of `path`, in life order (the index's list if there is
    one, else the consecutive ``-r<n>`` files)."""
    first, _ = part_of(path)
    idx = index_path(first)
    if idx.is_file():
        try:
            names = [p["file"] for p in json.loads(idx.read_text())["parts"]]
            return [first.with_name(n) for n in names if first.with_name(n).is_file()]
        except (ValueError, KeyError, TypeError):
            pass
    parts, life = [], 0
    while part_path(first, life).is_file():
        parts.append(part_path(first, life))
        life += 1
    return parts


def finalised(path: str | Path) -> bool:
    """True if the ``mcap`` default (seeking) reader opens `path` and finds its summary."""
    try:
        with open(path, "rb") as f:
            return make_reader(f).get_summary() is not None
    except Exception:  # noqa: BLE001 - any failure of the reader means "not finalised"
        return False


def recover(path: str | Path) -> int | None:
    """Rewrite an unfinalised part (a killed engine's) as a finalised MCAP with every complete
    record (metadata ``recovery`` says so); None if `path` is already finalised, else the
    number of messages kept. Atomic: the old file is replaced only once the new one is
    complete."""
    path = Path(path)
    if finalised(path):
        return None
    tmp = path.with_name(path.name + ".recovering")
    kept = 0
    with open(path, "rb") as src, open(tmp, "wb") as dst:
        w = Writer(dst, chunk_size=256 * 1024, compression=CompressionType.ZSTD)
        w.start(profile="", library="teleimpedance-console")
        schemas: dict[int, int] = {}
        channels: dict[int, int] = {}
        try:
            for rec in StreamReader(src, validate_crcs=True, record_size_limit=64 * 2**20).records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = w.register_schema(rec.name, rec.encoding, rec.data)
                elif isinstance(rec, Channel):
                    channels[rec.id] = w.register_channel(
                        rec.topic, rec.message_encoding, schemas.get(rec.schema_id, 0),
                        rec.metadata,
                    )  # fmt: skip
                elif isinstance(rec, Message) and rec.channel_id in channels:
                    w.add_message(
                        channels[rec.channel_id], log_time=rec.log_time, data=rec.data,
                        publish_time=rec.publish_time, sequence=rec.sequence,
                    )  # fmt: skip
                    kept += 1
                elif isinstance(rec, Metadata):
                    w.add_metadata(rec.name, rec.metadata)
        except Exception:  # noqa: BLE001 - the truncated tail of a killed writer
            pass
        w.add_metadata("recovery", {"reason": "no summary (engine killed)", "messages": str(kept)})
        w.finish()
    os.replace(tmp, path)
    return kept


def _stats(path: Path) -> dict[str, Any]:
    try:
        with open(path, "rb") as f:
            summary = make_reader(f).get_summary()
        st = summary.statistics if summary is not None else None
    except Exception:  # noqa: BLE001
        st = None
    if st is None:
        return {"messages": None, "first_log_ns": None, "last_log_ns": None}
    return {
        "messages": st.message_count,
        "first_log_ns": st.message_start_time,
        "last_log_ns": st.message_end_time,
    }


def begin_part(path: str | Path) -> dict[str, Any] | None:
    """Start part `path` of its session: recover the earlier parts, rewrite the index with
    them and this one, and return the gap since the previous part's last message
    (``{"after", "before", "from_ns", "to_ns", "gap_s"}``; None for the first part)."""
    path = Path(path)
    first, life = part_of(path)
    idx = index_path(first)
    old: dict[str, Any] = {}
    if idx.is_file():
        try:
            old = json.loads(idx.read_text())
        except ValueError:
            old = {}
    recovered = {p.get("file"): p.get("recovered", False) for p in old.get("parts", [])}
    parts = []
    for n in range(life):
        p = part_path(first, n)
        if not p.is_file():
            continue
        if recover(p) is not None:
            recovered[p.name] = True
        parts.append(
            {"file": p.name, "life": n, **_stats(p), "recovered": recovered.get(p.name, False)}
        )
    parts.append({"file": path.name, "life": life, "recovered": False})
    gaps = [g for g in old.get("gaps", []) if g.get("before") != path.name]
    gap = None
    if parts[:-1] and parts[-2]["last_log_ns"] is not None:
        now = time.time_ns()
        prev = parts[-2]
        gap = {
            "after": prev["file"],
            "before": path.name,
            "from_ns": prev["last_log_ns"],
            "to_ns": now,
            "gap_s": round((now - prev["last_log_ns"]) / 1e9, 3),
        }
        gaps.append(gap)
    doc = {"schema": SCHEMA, "session": first.stem, "parts": parts, "gaps": gaps}
    tmp = idx.with_name(idx.name + ".tmp")
    tmp.write_text(json.dumps(doc, indent=1))
    os.replace(tmp, idx)
    return gap


def recover_session(path: str | Path) -> list[Path]:
    """Recover every part of the session of `path` that no live recorder writes (not written
    for ``LIVE_S``); returns the parts, in order."""
    parts = session_parts(path)
    for p in parts:
        if time.time() - p.stat().st_mtime > LIVE_S:
            recover(p)
    return parts
