"""Silence by design (issue 20): a command prints its own line and nothing else.

``compare --um-per-px 1e-308`` printed 16 RuntimeWarning lines and exited 0 with
a meaningless distance; truncated TIFF stacks printed three tifffile warnings; a
lost Dask scheduler 36 lines from ``distributed``. Inside a command
(:func:`headless.cli.guard.command_policy`) NumPy's floating-point warnings are
errors, and library warnings and log records are kept for the bug log.
"""

from __future__ import annotations

import logging
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import main
from headless.cli import guard
from headless.commands import replay as replay_cli
from tests.conftest import SCENES

FIG3B = SCENES / "fig3b.json"


def replay_with(monkeypatch: pytest.MonkeyPatch, inject: object) -> None:
    real = replay_cli.run_scene

    def run_scene(*args: object, **kwargs: object) -> object:
        inject()  # type: ignore[operator]
        return real(*args, **kwargs)

    monkeypatch.setattr(replay_cli, "run_scene", run_scene)


def test_a_floating_point_overflow_inside_a_command_is_an_error_not_a_warning(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv(guard.LOG_ENV, str(tmp_path / "logs"))
    replay_with(monkeypatch, lambda: np.float64(1e308) * np.float64(10.0))
    assert main.main(["replay", str(FIG3B), "--out", str(tmp_path / "out")]) == guard.EXIT_BUG
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert len(lines) == 1 and "RuntimeWarning: overflow encountered" in lines[0], err
    assert not (tmp_path / "out").exists()


def test_library_warnings_and_log_records_stay_off_the_terminal_and_go_to_the_bug_log(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def noisy() -> None:
        logging.getLogger("tifffile").warning("TiffPage 2: truncated file")
        logging.getLogger("distributed.client").error("Lost connection to the scheduler")
        warnings.warn("a library's remark", UserWarning, stacklevel=1)

    replay_with(monkeypatch, noisy)
    assert main.main(["replay", str(FIG3B), "--out", str(tmp_path / "out")]) == 0
    err = capsys.readouterr().err
    assert err == ""
    # The same records, in a run that then fails with a bug, are in its log file.
    monkeypatch.setenv(guard.LOG_ENV, str(tmp_path / "logs"))

    def noisy_then_bug() -> None:
        noisy()
        raise ZeroDivisionError("injected")

    replay_with(monkeypatch, noisy_then_bug)
    assert main.main(["replay", str(FIG3B), "--out", str(tmp_path / "out2")]) == guard.EXIT_BUG
    assert len(capsys.readouterr().err.splitlines()) == 1
    (log,) = (tmp_path / "logs").iterdir()
    text = log.read_text()
    assert "log tifffile WARNING: TiffPage 2: truncated file" in text
    assert "log distributed.client ERROR: Lost connection to the scheduler" in text
    assert "warning UserWarning" in text and "a library's remark" in text


def test_outside_a_command_the_policy_is_gone() -> None:
    # Library users of sim_core keep Python's defaults: the policy is the commands' own.
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        with np.errstate(over="warn"):
            np.float64(1e308) * np.float64(10.0)
    assert [w.category for w in seen] == [RuntimeWarning]
    assert not any(
        isinstance(h, logging.Handler) and type(h).__name__ == "Held" for h in logging.getLogger().handlers
    )


def test_an_error_dropped_in_a_finalizer_stays_off_the_terminal(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # A full-disk synth to a folder printed a 10-line "Exception ignored" traceback: a file
    # object's finalizer failing to flush. Python hands such errors to sys.unraisablehook.
    import gc

    class Closes:
        def __del__(self) -> None:
            raise OSError(28, "No space left on device")

    def drop() -> None:
        Closes()
        gc.collect()

    guard.install_signal_handlers()  # as main.py does: the commands' hook is installed
    monkeypatch.setattr(sys, "unraisablehook", guard._dropped)
    monkeypatch.setattr(guard, "_previous_hook", sys.__unraisablehook__)  # Python's: prints
    replay_with(monkeypatch, drop)
    assert main.main(["replay", str(FIG3B), "--out", str(tmp_path / "out")]) == 0
    assert capsys.readouterr().err == ""
