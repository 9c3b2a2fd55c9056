"""A signal at every file-system step of replay, sweep, compare and track (issue 20).

The crash harness of ``tests/commands/test_crash_at_every_step_leaves_old_or_new.py`` with a
signal in place of the crash: a warm-up run lists the file-system calls a command makes; then,
for every edge k of them and a seeded sample of the repeated ones
(:func:`tests.builders.steps_to_hit`), a forked copy of this process runs the command with the
command's own handlers and sends itself SIGTERM or SIGINT just before its
k-th call, and ends the way ``main.py`` does (:func:`headless.cli.guard.finish`).
In the *storm* variant the process sends itself another signal before every
call after the k-th too, so the cleanup (the staging folder's removal, which
is hundreds of unlinks) meets a second, third, ... signal.

Each run must exit 130 / 143 with exactly one line on stderr and leave no
staging folder (without help from a next run), the output wholly old, or
wholly new when the signal came once it was being put in place (the line
then says so). Files beside the output are never touched.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import signal
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from headless.cli import guard
from headless.output import folder_swap
from tests.builders import figures_as_data, steps_to_hit
from tests.conftest import ROOT, SCENES

pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")

WRITE_FLAGS = os.O_WRONLY | os.O_RDWR | os.O_CREAT
STEP_CALLS = ("replace", "rename", "mkdir", "link", "unlink", "rmdir", "fsync", "symlink")


def tree(path: Path) -> dict[str, str]:
    """Every file under ``path`` (or ``path`` itself when it is a file), hashed."""
    if path.is_file():
        return {".": hashlib.sha256(path.read_bytes()).hexdigest()}
    out: dict[str, str] = {}
    for p in sorted(path.rglob("*")) if path.exists() else []:
        if p.is_file():
            out[str(p.relative_to(path))] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def install_signals(at: int, sig: int, storm: bool, counter: list[str]) -> None:
    """Wrap the file-system calls: list them in ``counter`` (``"name first-argument"``); signal
    this process before call ``at`` (0: never), and with ``storm`` before every later one too.
    Only this process's calls count: a sweep's pool workers are forked from it with the
    wrappers, and their own file work (numba's cache, when another test process has just
    rewritten it) is not the command's output."""
    me = os.getpid()

    def wrap(owner: object, name: str, counts: Callable[..., bool] = lambda *a, **k: True) -> None:
        real = getattr(owner, name)

        def hooked(*args: object, **kwargs: object) -> object:
            if os.getpid() == me and counts(*args, **kwargs):
                counter.append(f"{name} {args[0] if args else ''}")
                if at and (len(counter) == at or (storm and len(counter) > at)):
                    os.kill(os.getpid(), sig)
            return real(*args, **kwargs)

        setattr(owner, name, hooked)

    for name in STEP_CALLS:
        wrap(os, name)
    wrap(os, "open", lambda _path, flags, *a, **k: bool(flags & WRITE_FLAGS))
    wrap(folder_swap, "exchange")


def in_fork(argv: list[str], at: int, sig: int, storm: bool, cwd: Path) -> tuple[int, list[str], str]:
    """Run the command in a forked child signalled at step ``at``: (exit status, the file-system
    calls it made, one line each, stderr)."""
    import main

    fd, count_file = tempfile.mkstemp()
    os.close(fd)
    err_fd, err_file = tempfile.mkstemp()
    pid = os.fork()
    if pid == 0:  # the child: never returns into pytest
        status = 99
        try:
            os.chdir(cwd)
            os.dup2(err_fd, 2)
            figures_as_data()  # the transaction is checked here, not the pictures
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115 (the child ends by _exit)
            sys.stderr = open(2, "w", closefd=False)  # noqa: SIM115
            guard.install_signal_handlers()
            counter: list[str] = []
            install_signals(at, sig, storm, counter)
            status = main.main(argv)
            with open(count_file, "w") as fh:
                fh.write("\n".join(counter))
        finally:
            guard.finish(status)
    os.close(err_fd)
    _, wait_status = os.waitpid(pid, 0)
    steps = Path(count_file).read_text()
    err = Path(err_file).read_text()
    os.unlink(count_file)
    os.unlink(err_file)
    return os.waitstatus_to_exitcode(wait_status), steps.splitlines(), err


def staging_leftovers(parent: Path) -> list[str]:
    """Work folders and temporary files anywhere under ``parent``."""
    found = []
    for p in parent.rglob("*"):
        name = p.name
        if name.endswith(".tmp") or ".tmp." in name or folder_swap.IN_PLACE_PATTERN.fullmatch(name):
            found.append(str(p.relative_to(parent)))
    return found


def signal_everywhere(
    tmp_path: Path, old_argv: list[str], new_argv: list[str], out: Path, sig: int, storm: bool
) -> int:
    """The harness; returns the number of file-system steps of the new run. It signals at every
    edge of them and a seeded sample of the rest (:func:`tests.builders.steps_to_hit`)."""
    status, _, err = in_fork(old_argv, 0, sig, storm, tmp_path)
    assert status == 0, err
    beside = tmp_path / "beside.txt"
    beside.write_text("the user's file next to the output")
    old = tree(out)
    backup = tmp_path / "backup"
    if out.is_dir():
        shutil.copytree(out, backup)
    else:
        shutil.copy2(out, backup)

    def restore_old() -> None:
        if out.is_dir():
            shutil.rmtree(out)
            shutil.copytree(backup, out)
        else:
            shutil.copy2(backup, out)

    status, calls, err = in_fork(new_argv, 0, sig, storm, tmp_path)
    steps = len(calls)
    assert status in (0, 1) and steps >= 3, err  # a single file: open, fsync, replace
    new = tree(out)
    assert new != old
    expected = 128 + int(sig)
    name = signal.Signals(sig).name
    for k in steps_to_hit(calls):
        restore_old()
        status, _, err = in_fork(new_argv, k, sig, storm, tmp_path)
        lines = err.splitlines()
        assert status == expected, f"step {k} of {steps}: status {status}, stderr {err!r}"
        assert len(lines) == 1 and lines[0].startswith(f"interrupted ({name})"), f"step {k}: {err!r}"
        seen = tree(out)
        assert seen in (old, new), f"signal at step {k} of {steps} left a mix"
        if seen == new and seen != old:
            assert "complete" in lines[0], f"step {k}: the new output is in place but {lines[0]!r}"
        assert staging_leftovers(tmp_path) == [], f"signal at step {k} of {steps} left staging files"
        assert beside.read_text() == "the user's file next to the output"
    return steps


@pytest.mark.usefixtures("warm")
@pytest.mark.parametrize(("sig", "storm"), [(signal.SIGTERM, False), (signal.SIGINT, True)])
def test_replay_signalled_at_every_step(tmp_path: Path, sig: int, storm: bool) -> None:
    out = tmp_path / "out"
    old = ["replay", str(SCENES / "fig3b.json"), "--out", str(out), "--engine", "plain"]
    new = ["replay", str(SCENES / "fig2a.json"), "--out", str(out), "--engine", "plain"]
    assert signal_everywhere(tmp_path, old, new, out, sig, storm) > 20


@pytest.mark.usefixtures("warm")
def test_sweep_signalled_at_every_step_with_a_storm(tmp_path: Path) -> None:
    out = tmp_path / "out"
    old = ["sweep", str(SCENES / "fig2a.json"), "--param", "threshold=0.05:0.2:2", "--out", str(out)]
    new = ["sweep", str(SCENES / "fig2a.json"), "--param", "alpha=0.3:0.5:2", "--out", str(out)]
    signal_everywhere(tmp_path, old, new, out, signal.SIGTERM, True)


@pytest.fixture(scope="module")
def video(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """A short synthetic video of a straight filament and the scene traced from it."""
    import main
    from observe import synth

    tmp = tmp_path_factory.mktemp("video")
    lines, _ = synth.bending_filament(8)
    frames = synth.render_video((200, 240), [[ln] for ln in lines], synth.Look(debris=4))
    synth.write_tiff_stack(tmp / "v.tif", np.stack(frames), 0.5, fps=10)
    scene = tmp / "scene.json"
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        assert main.main(["trace", str(tmp / "v.tif"), "--out", str(scene)]) == 0
    finally:
        for sig, handler in handlers.items():
            signal.signal(sig, handler)
    return tmp / "v.tif", scene


@pytest.mark.usefixtures("warm")
def test_compare_signalled_at_every_step_with_a_storm(tmp_path: Path, video: tuple[Path, Path]) -> None:
    clip, scene = video
    out = tmp_path / "cmp"
    old = ["compare", str(clip), "--scene", str(scene), "--out", str(out), "--at", "0.5"]
    new = ["compare", str(clip), "--scene", str(scene), "--out", str(out)]
    signal_everywhere(tmp_path, old, new, out, signal.SIGINT, True)


@pytest.mark.usefixtures("warm")
def test_track_signalled_at_every_step(tmp_path: Path, video: tuple[Path, Path]) -> None:
    from sim_core.files.scene import load_scene

    clip, scene = video
    poly = np.asarray(load_scene(scene).robots[0].polyline_um)
    end = max(poly[0], poly[-1], key=lambda p: p[0])
    point = f"{end[0]},{end[1]}"
    out = tmp_path / "track.csv"
    base = ["track", str(clip), "--scene", str(scene), "--point", point, "--out", str(out)]
    signal_everywhere(tmp_path, [*base, "--fps", "5"], [*base, "--fps", "20"], out, signal.SIGTERM, True)


# --- before the command starts and after it returned ---------------------------------------

EARLY = """
import os, signal, sys, time
sys.path.insert(0, sys.argv[1])
from headless.cli import guard

guard.install_early()
os.kill(os.getpid(), signal.SIGTERM)  # as if during main.py's imports
time.sleep(5)
"""

LATE = """
import atexit, os, signal, sys, time
sys.path.insert(0, sys.argv[1])
from headless.cli import guard

guard.install_signal_handlers()


def slow_exit_handler():  # a pool or cluster shutting down at exit, hit by a signal
    os.kill(os.getpid(), signal.SIGINT)
    time.sleep(0.2)
    print("exit handler finished", flush=True)


atexit.register(slow_exit_handler)
guard.finish(0)
"""


def run_script(text: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", text, str(ROOT)], capture_output=True, text=True, timeout=30)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="signals as on Linux")
def test_a_signal_before_the_command_starts_ends_it_with_its_status_and_one_line() -> None:
    done = run_script(EARLY)
    assert done.returncode == 143
    assert done.stderr == "interrupted (SIGTERM) while starting; nothing was written\n"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="signals as on Linux")
def test_a_signal_during_the_exit_handlers_never_cuts_them_short() -> None:
    # Python would reset the handlers early in its teardown and die by the signal (rc -2).
    done = run_script(LATE)
    assert done.stdout == "exit handler finished\n"
    assert done.returncode == 130
    assert done.stderr == "interrupted (SIGINT) as the command ended; what it wrote is complete\n"
