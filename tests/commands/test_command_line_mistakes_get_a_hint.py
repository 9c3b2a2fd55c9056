"""The command line's common mistakes (issue 24): each one line, exit 2, the fix in it, and one prefix,
``command line: OPTION:``, for every option whose value is wrong."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import mfcr_cli
from tests.conftest import ROOT, SCENES

FIG2A = SCENES / "fig2a.json"


def run(capsys: pytest.CaptureFixture[str], *argv: str | Path) -> tuple[int, str, str]:
    """A command run in process: exit status, stdout, stderr."""
    capsys.readouterr()
    status = mfcr_cli.main([str(a) for a in argv])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def one_line(err: str) -> str:
    assert err.count("\n") == 1 and err.endswith("\n"), err
    return err.rstrip("\n")


def test_a_misspelt_command_names_the_one_meant(capsys, tmp_path) -> None:
    status, _, err = run(capsys, "repaly", FIG2A, "--out", tmp_path / "o")
    assert status == 2
    assert one_line(err).startswith("error: command line: COMMAND: expected one of sandbox, replay, ")
    assert err.endswith("got 'repaly' (did you mean 'replay'?)\n")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("before", [["--max-work", "10"], ["--max-work=10"], ["--max-w", "10"]])
def test_the_command_is_found_after_global_options_and_their_values(capsys, before) -> None:
    # "10" is --max-work's value, not the command: the misspelt word after it is the one named.
    status, _, err = run(capsys, *before, "repaly", FIG2A)
    assert status == 2 and one_line(err).endswith("got 'repaly' (did you mean 'replay'?)")


def test_a_word_far_from_every_command_gets_the_list_only(capsys) -> None:
    status, _, err = run(capsys, "xyzzy")
    assert status == 2 and "did you mean" not in one_line(err) and err.endswith("got 'xyzzy'\n")


@pytest.mark.parametrize(
    ("after", "shown"),
    [
        (["--max-work", "10"], "main.py --max-work 10 replay ..."),
        (["--max-input-mb=3"], "main.py --max-input-mb=3 replay ..."),
    ],
)
def test_a_global_option_after_the_command_says_it_goes_before(capsys, tmp_path, after, shown) -> None:
    status, _, err = run(capsys, "replay", FIG2A, "--out", tmp_path / "o", *after)
    assert status == 2
    option = after[0].split("=")[0]
    assert (
        one_line(err)
        == f"error: command line: {option}: a global option: give it before the command ({shown})"
    )
    assert list(tmp_path.iterdir()) == []


def test_an_unknown_option_after_the_command_keeps_argparse_s_message(capsys, tmp_path) -> None:
    with pytest.raises(SystemExit) as info:
        mfcr_cli.main(["replay", str(FIG2A), "--out", str(tmp_path / "o"), "--bogus"])
    assert info.value.code == 2
    assert "unrecognized arguments: --bogus" in capsys.readouterr().err


def test_fit_observed_a_folder_says_it_is_a_folder(capsys, tmp_path) -> None:
    status, _, err = run(capsys, "fit", "--scene", "fig2a", "--observed", SCENES, "--out", tmp_path / "o")
    assert status == 2
    expected = (
        f"error: command line: --observed: {str(SCENES)!r}: expected an observed shape (CSV file), found a"
    )
    expected += " folder"
    assert one_line(err) == expected
    status, _, err = run(
        capsys, "fit", "--scene", "fig2a", "--observed", tmp_path / "no.csv", "--out", tmp_path / "o"
    )
    assert (
        status == 2
        and one_line(err) == f"error: command line: --observed: {str(tmp_path / 'no.csv')!r}: file not found"
    )
    assert list(tmp_path.iterdir()) == []


OPTION_MISTAKES = {
    "engine": ["replay", "fig2a", "--out", "{out}", "--engine", "bogus"],
    "exaggerate": ["replay", "fig2a", "--out", "{out}", "--figure", "--exaggerate", "-3"],
    "target": ["plan", "--scene", "fig2a", "--target", "Q", "--out", "{out}"],
    "rod": ["replay", "fig2a", "--out", "{out}", "--compare", "rod", "--rod", "nosuch"],
    "scene": ["plan", "--scene", "nosuch", "--target", "P", "--out", "{out}"],
    "positional scene": ["replay", "nosuch", "--out", "{out}"],
    "param": ["sweep", "fig2a", "--param", "alpha=bad", "--out", "{out}"],
    "param count": ["sweep", "fig2a", "--param", "alpha=0.1:0.2:0", "--out", "{out}"],
    "scheduler": ["sweep", "fig2a", "--param", "alpha=0.1:0.2:2", "--scheduler", " ", "--out", "{out}"],
    "point": ["track", "v.mp4", "--scene", "fig2a", "--point", "1", "--out", "{out}.csv"],
    "workers": ["sweep", "fig2a", "--param", "alpha=0.1:0.2:2", "--workers", "-1", "--out", "{out}"],
    "screenshots": ["sandbox", "fig2a", "--frames", "1", "--screenshots", "{file}"],
}


@pytest.mark.parametrize("argv", OPTION_MISTAKES.values(), ids=OPTION_MISTAKES.keys())
def test_every_option_error_has_the_one_prefix(capsys, tmp_path, monkeypatch, argv) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "a-file").write_text("x")
    names = {"out": str(tmp_path / "out"), "file": str(tmp_path / "a-file")}
    status, _, err = run(capsys, *(a.format(**names) for a in argv))
    assert status == 2
    # "command line", then the option (or the positional's name), then what is wrong.
    assert re.fullmatch(r"error: command line: (--[a-z-]+|--param \S+|SCENE): \S.*", one_line(err)), err
    assert not (tmp_path / "out").exists()


def test_an_absolute_out_is_shown_once_and_a_relative_one_with_its_absolute(
    capsys, tmp_path, monkeypatch
) -> None:
    out = tmp_path / "abs"
    status, printed, _ = run(capsys, "replay", "fig2a", "--out", out)
    assert status == 0 and printed.splitlines()[0] == f"fig2a: converged; files in {out}:"
    monkeypatch.chdir(tmp_path)
    status, printed, _ = run(capsys, "replay", "fig2a", "--out", "rel")
    assert status == 0 and printed.splitlines()[0] == f"fig2a: converged; files in rel ({tmp_path / 'rel'}):"


def installed_copy(site: Path) -> None:
    """The files ``pip install .`` puts in site-packages, laid out as pyproject.toml declares them:
    the packages, ``mfcr_cli``, and assets/ as the package data of ``mfcr_assets``."""
    setup = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    for package in setup["packages"]:
        top, _, rest = package.partition(".")
        source = ROOT / setup["package-dir"].get(top, top) / rest.replace(".", "/")
        target = site / package.replace(".", "/")
        target.mkdir(parents=True, exist_ok=True)
        patterns = ["*.py", *setup["package-data"].get(package, [])]
        for pattern in patterns:
            for f in source.glob(pattern):
                shutil.copy2(f, target / f.name)
    for module in setup["py-modules"]:
        shutil.copy2(ROOT / f"{module}.py", site / f"{module}.py")


def test_an_installed_mfcr_replays_a_shipped_scene_by_name_from_any_folder(tmp_path) -> None:
    site, elsewhere = tmp_path / "site", tmp_path / "elsewhere"
    installed_copy(site)
    elsewhere.mkdir()
    env = {**os.environ, "PYTHONPATH": str(site), "SDL_VIDEODRIVER": "dummy", "SDL_AUDIODRIVER": "dummy"}
    code = "import sys, mfcr_cli, sim_core.files as f; print(f.SCENES_DIR); "
    code += "sys.exit(mfcr_cli.main(sys.argv[1:], 'mfcr'))"
    done = subprocess.run(
        [sys.executable, "-P", "-c", code, "replay", "fig2a", "--out", "out"],
        cwd=elsewhere, env=env, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[0] == str(site / "mfcr_assets" / "scenes")  # not the checkout's
    assert (elsewhere / "out" / "result.json").is_file()
