"""`make bench` rewrites docs/benchmarks.md but keeps the hand-written before/after part."""

from pathlib import Path

from bench.suite import KEPT_FROM, write_markdown

RES: dict[str, object] = {
    "ncon": 11,
    "nefc": 49,
    "grip_force_N": 73.2,
    "mj_step_us": 50.0,
    "plant_step_us": 115.0,
    "read_sensors_us": 27.0,
}


def test_rewrite_keeps_the_before_after_sections(tmp_path: Path) -> None:
    out = tmp_path / "benchmarks.md"
    write_markdown(RES, out, ["## Engine", "", "first run", ""])
    assert KEPT_FROM not in out.read_text()
    out.write_text(out.read_text() + f"\n{KEPT_FROM} (by hand)\n\n| a | b |\n")
    write_markdown({**RES, "plant_step_us": 99.0}, out, ["## Engine", "", "second run", ""])
    text = out.read_text()
    assert "second run" in text and "first run" not in text
    assert "99.0 us/step" in text
    assert text.count(KEPT_FROM) == 1
    assert text.endswith(f"{KEPT_FROM} (by hand)\n\n| a | b |\n")
    assert text.index("second run") < text.index(KEPT_FROM)
