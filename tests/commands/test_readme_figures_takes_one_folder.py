"""`python -m headless.reports.readme_figures [DIR]`: an option is never taken for the folder."""

from __future__ import annotations

from pathlib import Path

import pytest

from headless.reports import readme_figures


@pytest.mark.parametrize("argv", [["--help"], ["-h"]])
def test_help_prints_the_usage_and_writes_nothing(
    argv: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    assert readme_figures.main(argv) == 0
    assert capsys.readouterr().out.startswith("usage: python -m headless.reports.readme_figures [DIR]")
    assert list(tmp_path.iterdir()) == []  # no folder called "--help"


@pytest.mark.parametrize("argv", [["--out"], ["a", "b"]])
def test_an_unknown_option_or_two_folders_is_one_line_exit_2(
    argv: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    assert readme_figures.main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: command line: ") and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []
