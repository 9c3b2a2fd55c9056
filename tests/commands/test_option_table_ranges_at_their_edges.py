"""The one option layer (sim_core/options.py) at its exact edges, and the limits as arguments.

Each range is tested at its edge: the bound itself is accepted, the next value
past it is refused, in the one-line form of a bad scene field. The limits
(--max-work, --max-input-mb) reach the library as arguments: the environment
variables that used to carry them neither change a run nor get written.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

import main
from sim_core.errors import InputError
from sim_core.options import MAX_SEED, NUMBERS, parse_size
from tests.conftest import SCENES

FIG2A = SCENES / "fig2a.json"


@pytest.mark.parametrize(
    ("option", "inside", "outside"),
    [
        ("--fps", "0.001", "0.000999"),
        ("--fps", "10000", "10000.001"),
        ("--hold-s", "0", "-1e-300"),
        ("--hold-s", "3600", "3600.0000001"),
        ("--margin-um", "10000", "10000.01"),
        ("--um-per-px", "0.001", "0.00099"),
        ("--um-per-px", "1000", "1000.0001"),
        ("--connect-timeout", "0.1", "0.099"),
        ("--exaggerate", "0.01", "0.0099"),
        ("--min-quality", "-1", "-1.0000001"),
        ("--seed", str(MAX_SEED), str(MAX_SEED + 1)),
        ("--seed", "0", "-1"),
        ("--workers", "1024", "1025"),
        ("--trace-every", "1", "0"),
        ("--max-input-mb", "1e-6", "9.9e-7"),
    ],
)
def test_each_bound_is_accepted_and_the_next_value_refused(option: str, inside: str, outside: str) -> None:
    spec = NUMBERS[option]
    assert spec(inside) == (int(inside) if spec.whole else float(inside))
    with pytest.raises(InputError) as info:
        spec(outside)
    assert (info.value.where, info.value.field) == ("command line", option)
    assert str(info.value) == f"command line: {option}: expected {spec.expected()}, got {outside}"


@pytest.mark.parametrize("text", ["nan", "inf", "-inf", "1e400", "abc", "", "0x10", "1,5"])
def test_not_a_finite_number_is_refused_whatever_the_range(text: str) -> None:
    with pytest.raises(InputError, match=r"^command line: --start-s: expected a number >= 0 and <= 1e\+06"):
        NUMBERS["--start-s"](text)


@pytest.mark.parametrize("text", ["1.0", "1e3", "9" * 5000, "8.5"])
def test_a_whole_number_option_takes_digits_only(text: str) -> None:
    # int() refuses "1.0" and a 5000-digit string (beyond Python's digit limit): both exit 2, not 3.
    with pytest.raises(InputError, match=r"^command line: --frames: expected a whole number >= 1 and <= "):
        NUMBERS["--frames"](text)


def test_bits_takes_only_its_two_values() -> None:
    assert NUMBERS["--bits"]("8") == 8 and NUMBERS["--bits"]("16") == 16
    with pytest.raises(InputError, match=r"^command line: --bits: expected one of 8, 16, got 12$"):
        NUMBERS["--bits"]("12")


def test_a_long_refused_value_is_shortened() -> None:
    with pytest.raises(InputError) as info:
        NUMBERS["--fps"]("7" * 400)
    assert str(info.value).endswith("got " + "7" * 40 + "...")


def test_the_issues_fps_example_reads_as_a_scene_field_error(capsys: pytest.CaptureFixture[str]) -> None:
    # Refused while parsing: no video is opened (this one does not even exist).
    status = main.main(["compare", "no.mp4", "--scene", str(FIG2A), "--out", "o", "--fps=1e-308"])
    assert status == 2
    assert capsys.readouterr().err == (
        "error: command line: --fps: expected a number >= 0.001 and <= 10000 (frames per s), got 1e-308\n"
    )


@pytest.mark.parametrize(
    ("text", "ok"),
    [
        ("640x480", (640, 480)),
        ("16384x16384", (16384, 16384)),
        ("639x480", None),
        ("640x479", None),
        ("16385x600", None),
        ("1e9x5", None),
        ("800", None),
        ("axb", None),
    ],
)
def test_the_window_size_at_its_edges(text: str, ok: tuple[int, int] | None) -> None:
    if ok is not None:
        assert parse_size(text) == ok
    else:
        with pytest.raises(
            InputError, match=r"^command line: --size: expected WIDTHxHEIGHT in px from 640x480"
        ):
            parse_size(text)


def test_max_input_mb_reaches_the_reader_and_the_environment_does_not(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    size = FIG2A.stat().st_size
    # The old variable, set to refuse everything, no longer matters ...
    monkeypatch.setenv("MFCR_MAX_INPUT_MB", "1e-9")
    monkeypatch.setenv("MFCR_MAX_WORK", "1")
    out = str(tmp_path / "out")
    assert main.main(["replay", str(FIG2A), "--out", out, "--engine", "plain"]) == 0
    # ... and the option does, to the byte.
    smaller = repr((size - 1) / 1e6)
    assert main.main(["--max-input-mb", smaller, "replay", str(FIG2A), "--out", out]) == 2
    assert f"of at most {(size - 1) / 1e6:g} MB" in capsys.readouterr().err


def test_max_work_arrives_as_the_budget_argument_not_through_the_environment(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from sim_core.studies import budget

    seen: list[tuple[float, str | None]] = []
    real = budget.refuse_over_budget

    def spy(total: float, limit: float, what: str) -> None:
        seen.append((limit, os.environ.get("MFCR_MAX_WORK")))
        real(total, limit, what)

    monkeypatch.setattr(budget, "refuse_over_budget", spy)
    monkeypatch.delenv("MFCR_MAX_WORK", raising=False)
    args = ["--max-work", "1e12", "replay", str(FIG2A), "--out", str(tmp_path / "o"), "--engine", "plain"]
    assert main.main(args) == 0
    assert seen == [(1e12, None)]
