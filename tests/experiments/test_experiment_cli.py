"""Bad command-line input: a clear error naming the field and its allowed range, exit 2."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from launcher.cli import main


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["run", "--object", "teapot"], r"--object: got 'teapot'; allowed one of \['mug'"),
        (
            ["run", "--mode", "floppy"],
            r"--mode: got 'floppy'; allowed one of \['stiff', 'compliant', 'teleimpedance'\]",
        ),
        (["run", "--emg", "fds=1.5,edc=0.2"], r"--emg fds: got 1.5; allowed \[0, 1\]"),
        (["run", "--emg", "fds=0.5,edc=-0.1"], r"--emg edc: got -0.1; allowed \[0, 1\]"),
        (["run", "--emg", "fds=nan,edc=0.1"], r"--emg fds: got nan; allowed \[0, 1\]"),
        (["run", "--emg", "fds=0.5"], r"--emg: both fds and edc are needed"),
        (["run", "--emg", "flex=0.5,edc=0.1"], r"--emg: expected fds=X,edc=Y"),
        (["run", "--duration", "-2"], r"--duration: got -2.0; allowed \(0, 600.0\] s"),
        (["run", "--duration", "0"], r"--duration: got 0.0; allowed"),
        (["run", "--seed", "-1"], r"--seed: got -1; allowed an integer"),
        (
            ["experiment", "fig99"],
            r"NAME: unknown experiment 'fig99'; allowed \['teleimpedance-grasp'",
        ),
        (["experiment", "observer", "--workers", "0"], r"--workers: got 0; allowed \[1, 16\]"),
    ],
)
def test_bad_input_exits_2_naming_field_and_range(argv, message, capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert __import__("re").search(message, err), err


def test_console_script_exit_code() -> None:
    """The installed entry point (a real process) exits 2 on bad EMG."""
    exe = Path(sys.executable).with_name("teleimpedance")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "launcher.cli"]
    p = subprocess.run(
        [*cmd, "run", "--emg", "fds=2,edc=0"], capture_output=True, text=True, timeout=60
    )
    assert p.returncode == 2
    assert "--emg fds: got 2.0; allowed [0, 1]" in p.stderr
    assert p.stdout == ""
