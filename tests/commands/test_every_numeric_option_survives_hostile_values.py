"""Every numeric option of every command, fed hostile values: exit 0 or 2, never a bug.

One property test per command draws one of its numeric options (and the two
limits every command takes) and one hostile value (0, negative, NaN, inf,
1e-308, 1e308, a huge integer, text). The run must end with status 0 or 2,
never 3 (an internal error), print no traceback and no warning, and on status
0 leave a complete output. A value refused must be refused while parsing, in
the one-line form of a bad scene field, before anything is written.
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import main
import mfcr_cli
from sim_core.errors import InputError
from sim_core.files.scene import save_scene, scene_from_dict
from sim_core.options import NUMBERS, Number
from tests.conftest import examples

HOSTILE = ("0", "-1", "nan", "inf", "-inf", "1e-308", "1e308", "-1e308", "9" * 400, "abc", "", "0x10")
"""Values no option should turn into a bug: edges of float, a 400-digit integer, text."""
LIMITS = ("--max-work", "--max-input-mb")

SCENE = {
    "format": "mfcr-scene",
    "version": 1,
    "model": {"reading": "follow"},
    "robots": [{"polyline_um": [[20, 20], [80, 20]]}],
    "pushes": [{"stress": [{"index": 12, "path_um": [[80, 30]]}]}],
}
"""A 60 um robot (13 points) whose far end is pushed 10 um: four steps, a small video."""


@pytest.fixture(scope="module")
def world(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A scene, its filmed video, a track, an observed shape and a target, made once."""
    root = tmp_path_factory.mktemp("world")
    scene = root / "s.json"
    save_scene(scene_from_dict(SCENE, str(scene)), scene)
    film = ["synth", str(scene), "--out", str(root / "v.tif"), "--hold-s", "0.2", "--margin-um", "20"]
    assert main.main(film) == 0  # the wide margin keeps the scale bar clear of the filament
    (root / "track.csv").write_text("time_s,x_um,y_um\n0,80,20\n0.2,80,25\n0.4,80,30\n")
    (root / "target.csv").write_text("x_um,y_um\n20,20\n50,22\n80,28\n")
    return root


_runs = itertools.count()


def base(command: str, world: Path, out: Path) -> list[str]:
    """A small run of ``command`` that succeeds as it stands (exit 0)."""
    s, v, o = str(world / "s.json"), str(world / "v.tif"), str(out)
    target = str(world / "target.csv")
    return {
        "replay": ["replay", s, "--out", o, "--engine", "plain", "--figure"],
        "import-track": ["import-track", str(world / "track.csv"), "--scene", s, "--out", o],
        "sweep": ["sweep", s, "--param", "alpha=0.3:0.5:2", "--out", o, "--workers", "1"],
        "plan": [
            "plan",
            "--scene",
            s,
            "--target",
            target,
            "--out",
            o,
            "--evaluations",
            "2",
            "--engine",
            "plain",
        ],
        "fit": [
            *("fit", "--scene", s, "--observed", target, "--out", o, "--evaluations", "2"),
            *("--reading", "follow", "--workers", "1", "--engine", "plain"),
        ],
        "loop": [
            *("loop", "--scene", s, "--target", target, "--out", o, "--evaluations", "2"),
            *("--engine", "plain", "--plant", "follow", "--rounds", "1"),
        ],
        "trace": ["trace", v, "--out", o],
        "track": ["track", v, "--scene", s, "--point", "80,20", "--out", o],
        "synth": ["synth", s, "--out", o],
        "compare": ["compare", v, "--scene", s, "--out", o, "--engine", "plain"],
        "sandbox": [
            *("sandbox", s, "--frames", "2", "--screenshots", str(out.parent / "shots")),
            *("--state-file", str(out.parent / "state.json")),
        ],
    }[command]


OUT_NAMES = {
    "import-track": "new.json",
    "trace": "traced.json",
    "track": "track.csv",
    "synth": "film.tif",
}


def complete(command: str, out: Path) -> bool:
    """Whether a run that exited 0 left its whole output (the main file of each command)."""
    if command == "sandbox":
        return True  # it writes nothing unless asked
    if OUT_NAMES.get(command):
        return out.is_file() and out.stat().st_size > 0
    must = {
        "replay": ["result.json", "final.csv", "figure.png"],
        "sweep": ["results.csv", "sweep.json", "overlay.png"],
        "plan": ["plan.json", "plan-report.json", "plan.png"],
        "fit": ["fit.json", "fitted-scene.json", "fit.png"],
        "loop": ["rounds.csv", "loop.json", "executed.json"],
        "compare": ["compare.json", "distance.csv", "compare.mp4"],
    }[command]
    return all((out / name).is_file() and (out / name).stat().st_size > 0 for name in must)


def numeric_options(command: str) -> list[str]:
    """The command's numeric options, as its parser declares them."""
    sub = _subparser(command)
    found = [a.option_strings[0] for a in sub._actions if isinstance(a.type, Number)]
    return sorted(found)


def _subparser(command: str) -> argparse.ArgumentParser:
    parser = mfcr_cli.build_parser(only=command)
    subs = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return subs.choices[command]


def check_run(command: str, option: str, value: str, world: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = world / f"run-{next(_runs)}"
    run.mkdir()
    out = run / OUT_NAMES.get(command, "out")
    argv = base(command, world, out)
    setting = f"{option}={value}"
    argv = [setting, *argv] if option in LIMITS else [*argv, setting]
    capsys.readouterr()
    status = main.main(argv)
    captured = capsys.readouterr()
    err = captured.err
    assert status in (0, 2), (argv, status, err)
    assert "Traceback" not in err and "internal error" not in err, err
    assert "Warning" not in err and "warning" not in err.lower(), err
    if status == 0:
        assert complete(command, out), (argv, sorted(p.name for p in run.rglob("*")))
    else:
        assert err.count("\n") == 1 and err.startswith("error: "), err
        if not _accepted(option, value):  # refused while parsing, before anything is written
            assert err.startswith(f"error: command line: {option}: expected "), err
            assert not out.exists()


def _accepted(option: str, value: str) -> bool:
    try:
        NUMBERS[option](value)
    except InputError:
        return False
    return True


COMMANDS = list(mfcr_cli.COMMANDS)


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_declares_its_numbers_in_the_one_table(command: str) -> None:
    # No numeric option slips past the table: an int/float type would skip the range check.
    sub = _subparser(command)
    for action in sub._actions:
        assert action.type not in (int, float), (command, action.option_strings)
        if isinstance(action.type, Number):
            assert action.type is NUMBERS[action.option_strings[0]]


@pytest.mark.parametrize("command", COMMANDS)
@settings(max_examples=examples(14), suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_hostile_numbers_give_exit_0_or_2_never_a_bug(
    command: str, data: st.DataObject, world: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    option = data.draw(st.sampled_from([*numeric_options(command), *LIMITS]), label="option")
    value = data.draw(st.sampled_from(HOSTILE), label="value")
    check_run(command, option, value, world, capsys)


@pytest.mark.parametrize("command", COMMANDS)
def test_the_small_run_each_property_starts_from_succeeds(
    command: str, world: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # Without this the property could pass on commands that fail whatever the option.
    run = world / f"run-{next(_runs)}"
    run.mkdir()
    out = run / OUT_NAMES.get(command, "out")
    assert main.main(base(command, world, out)) == 0, capsys.readouterr().err
    assert complete(command, out)
