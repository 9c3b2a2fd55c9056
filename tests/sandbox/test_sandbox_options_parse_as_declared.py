"""The sandbox's command line, option by option: every default, every option given once, and
the recovery pair refused together. ``sandbox.cli.add_arguments`` declares them in groups;
a group left out or an option moved to the wrong type shows here."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from sandbox.cli import DEFAULT_SCENE, add_arguments


def parse(argv: list[str]) -> dict[str, object]:
    parser = argparse.ArgumentParser(prog="sandbox")
    add_arguments(parser)
    return vars(parser.parse_args(argv))


def test_no_option_gives_every_default() -> None:
    assert parse([]) == {
        "scene": DEFAULT_SCENE,
        "screenshots": Path("screenshots"),
        "scale": 1.0,
        "save": None,
        "recover": None,
        "size": (1280, 780),
        "state_file": None,
        "target": None,
        "plan_evaluations": 400,
        "background": None,
        "um_per_px": None,
        "engine": "auto",
        "record_format": "mp4",
        "frames": None,
        "shot": None,
    }


def test_every_option_given_reaches_its_field_with_its_type() -> None:
    argv = ["s.json", "--screenshots", "shots", "--scale", "2", "--save", "a.json", "--recover",
            "--size", "800x600", "--state-file", "st.json", "--target", "U",
            "--plan-evaluations", "7", "--background", "b.png", "--um-per-px", "0.5",
            "--engine", "plain", "--record-format", "gif", "--frames", "3", "--shot", "x.png"]  # fmt: skip
    assert parse(argv) == {
        "scene": Path("s.json"),
        "screenshots": Path("shots"),
        "scale": 2.0,
        "save": Path("a.json"),
        "recover": True,
        "size": (800, 600),
        "state_file": Path("st.json"),
        "target": "U",
        "plan_evaluations": 7,
        "background": "b.png",
        "um_per_px": 0.5,
        "engine": "plain",
        "record_format": "gif",
        "frames": 3,
        "shot": Path("x.png"),
    }


def test_no_recover_is_false_and_the_pair_together_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    assert parse(["--no-recover"])["recover"] is False
    with pytest.raises(SystemExit):
        parse(["--recover", "--no-recover"])
    assert "not allowed with argument" in capsys.readouterr().err
