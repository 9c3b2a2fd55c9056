"""A run owns exactly what it writes (issue 20's data-loss fix).

The output folder's manifest (``.mfcr-outputs.json``) names, per command, the
files its last run there wrote. Only those, when the next run of the same
command does not write them again, are removed. Every other file stays, at any
depth: the user's notes, files named like outputs, earlier results in
subfolders, results beside the folder. ``--out`` naming the root, the home
folder, the current folder or a folder above it is refused.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

import main
from headless.output import folder_swap
from headless.output.folder_swap import MANIFEST, read_manifest, safe_relative
from headless.output.staging import staged_dir
from tests.conftest import SCENES


def tree(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder``, relative path -> bytes."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def replay(*args: object) -> int:
    return main.main(["replay", *map(str, args), "--engine", "plain"])


def test_earlier_results_in_subfolders_survive_a_replay_into_the_folder_above(tmp_path: Path) -> None:
    res = tmp_path / "res"
    assert replay(SCENES / "fig3b.json", "--out", res / "fig3b") == 0
    assert replay(SCENES / "fig3c.json", "--out", res / "fig3c") == 0
    before = tree(res)
    assert sum(1 for k in before if "/push-" in k) >= 8  # the names the old rule deleted at depth
    assert replay(SCENES / "fig2a.json", "--out", res) == 0
    after = tree(res)
    assert {k: after.get(k) for k in before} == before
    assert "push-01.csv" in after and "result.json" in after


def test_files_named_like_outputs_that_no_run_wrote_stay(tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert replay(SCENES / "fig3b.json", "--out", out) == 0  # three pushes
    (out / "push-07.csv").write_text("mine")
    (out / "frames").mkdir()
    (out / "frames" / "frame-00001.png").write_bytes(b"mine too")
    assert replay(SCENES / "fig2a.json", "--out", out) == 0  # one push
    names = set(tree(out))
    # fig3b's own push-02/03 were written by the previous replay: replaced by the new result.
    assert not {"push-02.csv", "push-03.csv", "push-02.png", "push-03.png"} & names
    assert (out / "push-07.csv").read_text() == "mine"
    assert (out / "frames" / "frame-00001.png").read_bytes() == b"mine too"


def test_a_folder_without_a_manifest_loses_nothing(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    for name in ("push-01.csv", "push-03.csv", "frame-00004.png", "result.json"):
        (out / name).write_text("written by an older version, or by hand")
    assert replay(SCENES / "fig2a.json", "--out", out) == 0
    assert (out / "push-03.csv").read_text() == "written by an older version, or by hand"
    assert (out / "frame-00004.png").exists()
    assert (out / "result.json").read_text() != "written by an older version, or by hand"  # replaced


def test_the_manifest_names_what_the_run_wrote_and_not_itself(tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert replay(SCENES / "fig3b.json", "--out", out) == 0
    owners = read_manifest(out)
    files = sorted(k for k in tree(out) if k != MANIFEST)
    assert owners == {"replay": files}
    data = json.loads((out / MANIFEST).read_text())
    assert data["format"] == "mfcr-outputs" and data["version"] == 1


@pytest.mark.slow  # runs every command into one folder
def test_another_commands_files_stay_and_each_command_removes_only_its_own(tmp_path: Path) -> None:
    out = tmp_path / "out"
    sweep = ["sweep", str(SCENES / "fig2a.json"), "--param", "alpha=0.3:0.5:2", "--out", str(out)]
    assert main.main(sweep) == 0
    assert (out / "shapes.csv").exists()
    assert replay(SCENES / "fig3b.json", "--out", out) == 0
    assert (out / "shapes.csv").exists()  # the sweep's, not the replay's
    replayed = {k: v for k, v in tree(out).items() if k.startswith("push-")}
    assert main.main([*sweep, "--no-shapes"]) == 0
    # The sweep's earlier shapes.csv is its own stale output; the replay's files are not.
    assert not (out / "shapes.csv").exists()
    assert {k: v for k, v in tree(out).items() if k.startswith("push-")} == replayed
    assert set(read_manifest(out)) == {"replay", "sweep"}


def test_a_file_written_by_a_second_command_belongs_to_it_alone(tmp_path: Path) -> None:
    out = tmp_path / "out"
    with staged_dir(out, owner="one") as tmp:
        (tmp / "shared.txt").write_text("one")
        (tmp / "a.txt").write_text("one")
    with staged_dir(out, owner="two") as tmp:
        (tmp / "shared.txt").write_text("two")
    assert read_manifest(out) == {"one": ["a.txt"], "two": ["shared.txt"]}
    with staged_dir(out, owner="one") as tmp:
        (tmp / "b.txt").write_text("one")
    # one's a.txt is stale; shared.txt is two's now and stays.
    assert sorted(k for k in tree(out) if k != MANIFEST) == ["b.txt", "shared.txt"]


@pytest.mark.parametrize(
    "name",
    ["../outside.txt", "/abs/outside.txt", "sub/../../outside.txt", "..", ".", "", "a\0b", 7, None],
)
def test_a_hostile_manifest_never_reaches_outside_the_folder(tmp_path: Path, name: object) -> None:
    assert safe_relative(name) is None
    out = tmp_path / "out"
    outside = tmp_path / "outside.txt"
    outside.write_text("keep")
    out.mkdir()
    (out / MANIFEST).write_text(
        json.dumps({"format": "mfcr-outputs", "version": 1, "written_by": {"replay": [name]}})
    )
    with staged_dir(out, owner="replay") as tmp:
        (tmp / "new.txt").write_text("new")
    assert outside.read_text() == "keep"


def test_safe_relative_keeps_plain_paths_and_normalises_them() -> None:
    assert safe_relative("push-01.csv") == "push-01.csv"
    assert safe_relative("frames/./frame-00001.png") == "frames/frame-00001.png"
    assert safe_relative("a/b/../c.csv") == "a/c.csv"  # stays inside: allowed


def test_a_stale_name_through_a_linked_folder_is_not_followed(tmp_path: Path) -> None:
    out = tmp_path / "out"
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "push-01.csv").write_text("somebody else's")
    with staged_dir(out, owner="replay") as tmp:
        (tmp / "sub").mkdir()
        (tmp / "sub" / "push-01.csv").write_text("ours")
    for path in (out / "sub" / "push-01.csv",):
        path.unlink()
    (out / "sub").rmdir()
    os.symlink(elsewhere, out / "sub")  # the user replaced our folder by a link
    for in_place in (False, True):
        with staged_dir(out, owner="replay", in_place=in_place) as tmp:
            (tmp / "other.txt").write_text("new")
        assert (elsewhere / "push-01.csv").read_text() == "somebody else's"
        assert (out / "sub").is_symlink()


def test_a_subfolder_that_became_a_result_of_its_own_is_kept_whole(tmp_path: Path) -> None:
    res = tmp_path / "res"
    both = [str(SCENES / "fig2a.json"), str(SCENES / "fig3b.json")]
    assert main.main(["replay", *both, "--out", str(res)]) == 0
    assert replay(SCENES / "fig3c.json", "--out", res / "fig3b") == 0  # now fig3b/ is its own result
    nested = tree(res / "fig3b")
    assert replay(SCENES / "fig2a.json", "--out", res) == 0
    assert tree(res / "fig3b") == nested
    assert not (res / "fig2a").exists()  # the previous replay's own subfolder is replaced


@pytest.mark.parametrize("in_place", [False, True])
def test_the_manifest_removes_outputs_in_both_swap_modes_and_empty_folders_go(
    tmp_path: Path, in_place: bool
) -> None:
    out = tmp_path / "out"
    with staged_dir(out, owner="replay") as tmp:
        (tmp / "frames").mkdir()
        (tmp / "frames" / "frame-00001.png").write_bytes(b"1")
        (tmp / "push-01.csv").write_text("1")
    (out / "notes").mkdir()
    with staged_dir(out, owner="replay", in_place=in_place) as tmp:
        (tmp / "push-01.csv").write_text("2")
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, "notes", "push-01.csv"]
    assert (out / "push-01.csv").read_text() == "2"


def test_an_old_versions_in_place_journal_removes_nothing(tmp_path: Path) -> None:
    out = tmp_path / "out"
    (out / "sub").mkdir(parents=True)
    (out / "sub" / "push-01.csv").write_text("an earlier result's")
    work = out / ".mfcr-work.abcdefgh.tmp"
    (work / "new").mkdir(parents=True)
    (work / "new" / "push-02.csv").write_text("new")
    journal = {"version": 1, "names": ["push-02.csv"], "stale": r"push-\d+\.csv"}
    (work / "journal").write_text(json.dumps(journal))
    folder_swap.recover(out)
    assert (out / "sub" / "push-01.csv").read_text() == "an earlier result's"
    assert (out / "push-02.csv").read_text() == "new"
    assert not work.exists()


def test_two_identical_runs_write_the_same_manifest(tmp_path: Path) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    assert replay(SCENES / "fig3b.json", "--out", a) == 0
    assert replay(SCENES / "fig3b.json", "--out", b) == 0
    assert (a / MANIFEST).read_bytes() == (b / MANIFEST).read_bytes()


@pytest.mark.parametrize(
    ("where", "why"),
    [
        ("/", "the root folder"),
        ("~", "the home folder"),
        (".", "the current folder"),
        ("..", "a folder above the current one"),
    ],
)
def test_out_naming_a_folder_that_holds_more_than_one_result_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], where: str, why: str
) -> None:
    home = tmp_path / "home"
    here = tmp_path / "work" / "here"
    home.mkdir()
    here.mkdir(parents=True)
    (here / "push-01.csv").write_text("someone's")
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.chdir(here)
    target = str(home) if where == "~" else where
    before = tree(tmp_path)
    assert main.main(["replay", str(SCENES / "fig2a.json"), "--out", target]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: {target}: --out: expected a folder of its own for the results, not {why}"]
    assert tree(tmp_path) == before


def test_a_folder_inside_the_current_one_is_fine(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert replay(SCENES / "fig2a.json", "--out", "res") == 0
    assert (tmp_path / "res" / "result.json").exists()
