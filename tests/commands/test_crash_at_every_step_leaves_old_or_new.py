"""Crash at every file-system step of a replay and of a sweep (the way SQLite tests commits).

A warm-up run counts the file-system calls a command makes (os.open for
writing, os.replace, os.rename, os.mkdir, os.link, os.unlink, os.rmdir,
os.fsync, os.symlink, the atomic exchange); then, for every edge k of them and
a seeded sample of the steps that repeat an edge's failure path
(:func:`tests.builders.steps_to_hit`: of a replay's 42 steps, 32), a forked copy
of this process runs the command and dies with ``os._exit`` just before its
k-th call, as a SIGKILL would. Figures are saved as digests of their data in
the children (:func:`tests.builders.figures_as_data`): the same steps, without
the drawing. After each crash the output folder must hold
wholly the old result or wholly the new one (a reader may look at any
instant), and the next run must clean up every leftover and give the new
result. The same is run with the two-rename fallback (no RENAME_EXCHANGE)
and in the file-by-file mode (forced, as for a parent folder that cannot be
written), whose weaker promise is checked as documented: whole once the next
run has recovered.

Around the output stand files the runs never wrote, which every run and every
crash must leave byte for byte: the user's notes, files named like outputs
(``push-01.csv``, ``frames/frame-00001.png``) at depth inside it, an earlier
result in a subfolder (written with its own ``--out``), and results beside it.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

import pytest

from headless.output import folder_swap
from tests.builders import figures_as_data, steps_to_hit
from tests.conftest import SCENES

pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")

CRASH_STATUS = 77
WRITE_FLAGS = os.O_WRONLY | os.O_RDWR | os.O_CREAT


def tree(folder: Path) -> dict[str, str]:
    """Every file under ``folder`` (hidden work folders of the file-by-file mode left out)."""
    out: dict[str, str] = {}
    if not folder.exists():
        return out
    for path in sorted(folder.rglob("*")):
        rel = path.relative_to(folder)
        if folder_swap.IN_PLACE_PATTERN.fullmatch(rel.parts[0]):
            continue
        if path.is_file():
            out[str(rel)] = hashlib.sha256(path.read_bytes()).hexdigest()
    return out


def install_crash(at: int, counter: list[str]) -> None:
    """Wrap the file-system calls: list them in ``counter`` (``"name first-argument"``); die
    before call number ``at`` (0: never).
    Only this process's calls count: a sweep's pool workers are forked from it with the
    wrappers, and a worker that dies at a count of its own (numba's cache, when another test
    process has just rewritten it) broke the pool instead of crashing the command."""
    me = os.getpid()

    def wrap(owner: object, name: str, counts: Callable[..., bool] = lambda *a, **k: True) -> None:
        real = getattr(owner, name)

        def hooked(*args: object, **kwargs: object) -> object:
            if os.getpid() == me and counts(*args, **kwargs):
                counter.append(f"{name} {args[0] if args else ''}")
                if len(counter) == at:
                    os._exit(CRASH_STATUS)
            return real(*args, **kwargs)

        setattr(owner, name, hooked)

    for name in ("replace", "rename", "mkdir", "link", "unlink", "rmdir", "fsync", "symlink"):
        wrap(os, name)
    wrap(os, "open", lambda _path, flags, *a, **k: bool(flags & WRITE_FLAGS))
    wrap(folder_swap, "exchange")


def in_fork(
    argv: list[str], at: int, cwd: Path, no_exchange: bool = False, in_place: bool = False
) -> tuple[int, list[str]]:
    """Run ``main.main(argv)`` in a forked child crashing at step ``at``; (exit code, the
    file-system calls it made, one line each)."""
    import main

    fd, count_file = tempfile.mkstemp()
    os.close(fd)
    pid = os.fork()
    if pid == 0:  # the child: never returns into pytest
        status = 99
        try:
            os.chdir(cwd)
            sys.stdout = sys.stderr = open(os.devnull, "w")  # noqa: SIM115 (the child ends by _exit)
            figures_as_data()  # the transaction is checked here, not the pictures
            if no_exchange:
                folder_swap.exchange = lambda a, b: False
            if in_place:
                folder_swap._needs_in_place = lambda dest: dest.exists()
            counter: list[str] = []
            install_crash(at, counter)
            status = main.main(argv)
            Path(count_file).write_text("\n".join(counter))
        finally:
            os._exit(status)
    _, wait_status = os.waitpid(pid, 0)
    text = Path(count_file).read_text()
    os.unlink(count_file)
    return os.waitstatus_to_exitcode(wait_status), text.splitlines()


def leftovers(parent: Path, out: Path) -> list[str]:
    found = [p.name for p in parent.iterdir() if folder_swap.work_pattern(out).fullmatch(p.name)]
    if out.is_dir():
        found += [p.name for p in out.iterdir() if folder_swap.IN_PLACE_PATTERN.fullmatch(p.name)]
    return found


def plant_neighbours(tmp_path: Path, out: Path) -> Path:
    """Files no run on ``out`` writes: inside it at depth, an earlier result below it, and
    results beside it. Returns the folder beside ``out`` holding the latter."""
    earlier = ["replay", str(SCENES / "fig3b.json"), "--engine", "plain"]
    beside = tmp_path / "beside"
    assert in_fork([*earlier, "--out", str(out / "earlier")], 0, tmp_path)[0] == 0
    assert in_fork([*earlier, "--out", str(beside / "result")], 0, tmp_path)[0] == 0
    (out / "notes.txt").write_text("the user's own file, kept by every run")
    (out / "mine" / "frames").mkdir(parents=True)
    (out / "mine" / "push-01.csv").write_text("the user's, named like an output")
    (out / "mine" / "frames" / "frame-00001.png").write_bytes(b"not ours")
    (beside / "push-01.csv").write_text("beside the output, named like one")
    return beside


def crash_everywhere(tmp_path: Path, old_argv: list[str], new_argv: list[str], mode: str) -> int:
    """The harness; returns the number of file-system steps of the new run. It crashes at
    every edge of them and a seeded sample of the rest (:func:`tests.builders.steps_to_hit`)."""
    out = tmp_path / "out"
    cwd = tmp_path
    flags = {"no_exchange": mode == "two-renames", "in_place": mode == "in-place"}
    out.mkdir()
    status, _ = in_fork(old_argv, 0, cwd)
    assert status == 0
    beside = plant_neighbours(tmp_path, out)
    old = tree(out)
    around = tree(beside)
    theirs = {k: v for k, v in old.items() if k.startswith(("earlier/", "mine/")) or k == "notes.txt"}
    assert len(theirs) > 8
    backup = tmp_path / "backup"
    shutil.copytree(out, backup)

    def restore_old() -> None:
        shutil.rmtree(out)
        shutil.copytree(backup, out)

    status, calls = in_fork(new_argv, 0, cwd, **flags)
    steps = len(calls)
    assert status == 0 and steps > 10
    new = tree(out)
    assert new != old
    assert {k: new.get(k) for k in theirs} == theirs  # not one file the runs did not write touched
    assert tree(beside) == around

    for k in steps_to_hit(calls):
        restore_old()
        status, _ = in_fork(new_argv, k, cwd, **flags)
        assert status == CRASH_STATUS, f"step {k}: the run did not reach its crash point"
        seen = tree(out)
        if mode == "two-renames" and not out.exists():
            # The fallback's documented window: DIR moved away, new not yet in; the journal
            # lets the next run finish it. Never a mix, and whole once recovered.
            assert any((w / "journal").exists() for w in tmp_path.glob(".out.*.tmp"))
            folder_swap.recover(out)
            seen = tree(out)
        if mode == "in-place":
            folder_swap.recover(out)  # the documented promise: whole once the next run recovered
            seen = tree(out)
        assert seen in (old, new), f"crash at step {k} of {steps} left a mix"
        # The next run cleans up and gives the new result.
        status, _ = in_fork(new_argv, 0, cwd, **flags)
        assert status == 0
        assert tree(out) == new, f"after the crash at step {k}"
        assert tree(beside) == around, f"after the crash at step {k}"
        assert leftovers(tmp_path, out) == [], f"after the crash at step {k}"
    return steps


MODES = ["exchange", "two-renames", "in-place"]


@pytest.mark.slow  # one forked run per file-system step: minutes
@pytest.mark.usefixtures("warm")
@pytest.mark.parametrize("mode", MODES)
def test_replay_crashed_at_every_step_leaves_old_or_new(tmp_path: Path, mode: str) -> None:
    out = str(tmp_path / "out")
    old = ["replay", str(SCENES / "fig3b.json"), "--out", out, "--engine", "plain"]
    new = ["replay", str(SCENES / "fig2a.json"), "--out", out, "--engine", "plain"]
    steps = crash_everywhere(tmp_path, old, new, mode)
    assert steps > 20  # every file, its fsync and rename, the journal and the swap


@pytest.mark.slow  # one forked run per file-system step: minutes
@pytest.mark.usefixtures("warm")
@pytest.mark.parametrize("mode", MODES[:2])
def test_sweep_crashed_at_every_step_leaves_old_or_new(tmp_path: Path, mode: str) -> None:
    out = str(tmp_path / "out")
    old = ["sweep", str(SCENES / "fig2a.json"), "--param", "threshold=0.05:0.2:2", "--out", out]
    new = ["sweep", str(SCENES / "fig2a.json"), "--param", "alpha=0.3:0.5:2", "--out", out]
    crash_everywhere(tmp_path, old, new, mode)


def test_a_live_runs_work_folder_is_never_removed(tmp_path: Path) -> None:
    # Another run still writing (its work folder locked) must not lose its folder.
    out = tmp_path / "out"
    swap = folder_swap.FolderSwap(out, owner="replay")
    build = swap.begin()
    (build / "a.txt").write_text("new")
    assert folder_swap.recover(out) == []
    assert (build / "a.txt").exists()
    swap.commit()
    assert (out / "a.txt").read_text() == "new" and leftovers(tmp_path, out) == []


def test_a_dead_runs_leftover_beside_the_folder_is_removed(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "result.json").write_text("old")
    dead = tmp_path / ".out.abcd1234.tmp"
    (dead / "new").mkdir(parents=True)
    (dead / "new" / "result.json").write_text("half")
    also = tmp_path / ".outer.abcd1234.tmp"  # another folder's: not ours to touch
    also.mkdir()
    inside = out / ".out.efgh5678.tmp"  # where earlier versions staged when the parent was read-only
    inside.mkdir()
    assert folder_swap.recover(out) == [
        "removed the leftover .out.abcd1234.tmp",
        "removed the leftover out/.out.efgh5678.tmp",
    ]
    assert not dead.exists() and also.exists() and not inside.exists()
    assert (out / "result.json").read_text() == "old"


if sys.platform.startswith("linux"):

    def test_exchange_swaps_two_folders(tmp_path: Path) -> None:
        a, b = tmp_path / "a", tmp_path / "b"
        a.mkdir()
        b.mkdir()
        (a / "x").write_text("a")
        (b / "x").write_text("b")
        assert folder_swap.exchange(a, b)
        assert (a / "x").read_text() == "b" and (b / "x").read_text() == "a"


def test_an_out_that_is_a_link_to_a_folder_stays_a_link(tmp_path: Path) -> None:
    real = tmp_path / "real"
    real.mkdir()
    (real / "old.txt").write_text("old")
    link = tmp_path / "link"
    link.symlink_to(real)
    swap = folder_swap.FolderSwap(link, owner="replay")
    (swap.begin() / "new.txt").write_text("new")
    swap.commit()
    assert link.is_symlink()
    assert sorted(p.name for p in link.iterdir()) == [folder_swap.MANIFEST, "new.txt", "old.txt"]
