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
            r"NAME: unknown experiment 'fig99'; allowed \['cuff-grasp', 'friction-estimation'",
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


#: A new paper's experiment, as an outside lab would drop it into server/experiments/.
NEW_EXPERIMENT = """
from pathlib import Path
from types import SimpleNamespace

NAME = "lab-demo"
DESCRIPTION = "a dropped-in experiment"
HANDS = ("kit_soft", "softhand")


def run(quick=False, progress=None, workers=1):
    return SimpleNamespace(summary={"quick": quick, "workers": workers})


def write_outputs(result, out_dir):
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "README.md").write_text("demo")
    return [out / "README.md"]
"""


def test_an_experiment_module_dropped_on_the_package_path_registers_itself(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """One module on ``server.experiments.__path__`` and nothing else: listed by ``--list``
    with its hands, run by ``experiment NAME`` (``run_experiment``), its hands checked; a
    helper module without ``run``/``write_outputs`` is not an experiment, and a second module
    declaring the same NAME is refused naming both files."""
    import sys

    import server.experiments as pkg

    extra = tmp_path / "lab"
    extra.mkdir()
    (extra / "lab_demo.py").write_text(NEW_EXPERIMENT)
    (extra / "lab_helpers.py").write_text('NAME = "helper"\n\ndef run():\n    pass\n')
    monkeypatch.setattr(pkg, "__path__", [*pkg.__path__, str(extra)])
    monkeypatch.delitem(sys.modules, "server.experiments.lab_demo", raising=False)
    assert "lab-demo" not in pkg.EXPERIMENTS  # not in any list written before
    assert main(["experiment", "--list"]) == 0
    listing = capsys.readouterr().out.splitlines()
    assert [ln.split()[:2] for ln in listing if ln.startswith("lab-demo")] == [
        ["lab-demo", "kit_soft,softhand"]
    ]
    assert not any(ln.startswith("helper") for ln in listing)
    assert len(listing) == len(pkg.EXPERIMENTS) + 1
    assert pkg.experiment_hands("lab-demo") == ("kit_soft", "softhand")
    out = tmp_path / "out"
    assert main(["experiment", "lab-demo", "--out", str(out), "--json", "--quick"]) == 0
    assert '"quick": true' in capsys.readouterr().out
    assert (out / "README.md").read_text() == "demo"
    with pytest.raises(SystemExit):
        main(["experiment", "lab-demo", "--hand", "ih2"])
    assert "supports ['kit_soft', 'softhand']" in capsys.readouterr().err
    (extra / "lab_copy.py").write_text(NEW_EXPERIMENT)
    with pytest.raises(ValueError, match=r"'lab-demo' is declared by both .*lab_copy.py"):
        pkg.discover_experiments()
    sys.modules.pop("server.experiments.lab_demo", None)


OPTIONED_EXPERIMENT = """
from pathlib import Path
from types import SimpleNamespace

NAME = "lab-options"
OPTIONS = {"colour": ("red", "blue")}


def run(quick=False, progress=None, workers=1, colour="red"):
    return SimpleNamespace(summary={"colour": colour})


def write_outputs(result, out_dir):
    return []
"""


def test_an_experiments_options_reach_its_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """A module's ``OPTIONS`` become ``--OPTION`` of ``experiment NAME`` (the first choice the
    default), passed to its ``run``; a value outside the choices exits 2 naming the option
    and the choices, and another experiment does not take the option."""
    import json
    import sys

    import server.experiments as pkg

    extra = tmp_path / "lab"
    extra.mkdir()
    (extra / "lab_options.py").write_text(OPTIONED_EXPERIMENT)
    monkeypatch.setattr(pkg, "__path__", [*pkg.__path__, str(extra)])
    monkeypatch.delitem(sys.modules, "server.experiments.lab_options", raising=False)
    assert pkg.experiment_options("lab-options") == {"colour": ("red", "blue")}
    for argv, colour in (([], "red"), (["--colour", "blue"], "blue")):
        assert main(["experiment", "lab-options", "--json", *argv]) == 0
        assert json.loads(capsys.readouterr().out)["colour"] == colour
    with pytest.raises(SystemExit) as exc:
        main(["experiment", "lab-options", "--colour", "green"])
    assert exc.value.code == 2
    assert "--colour: got 'green'; allowed ['red', 'blue']" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(["experiment", "observer", "--colour", "blue"])
    assert exc.value.code == 2
    assert "unrecognized arguments: --colour blue" in capsys.readouterr().err
    sys.modules.pop("server.experiments.lab_options", None)
