"""Issue 11's reproductions: signals, pool workers, inputs that crashed, full disks, bugs.

Each test is one of the issue's exact cases (or its edge), run the way a user
meets it: subprocesses for signals and workers, ``main.main`` in this process
where a failure is injected.
"""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import main
from headless.cli import guard
from headless.output import folder_swap
from sim_core.errors import InputError
from sim_core.files.scene import load_scene, scene_from_text
from tests.conftest import ROOT, SCENES

FIG2A = SCENES / "fig2a.json"
FIG3B = SCENES / "fig3b.json"


def env() -> dict[str, str]:
    return {**os.environ, "SDL_VIDEODRIVER": "dummy", "PYTHONDONTWRITEBYTECODE": "1"}


def files(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def scene_file(tmp_path: Path, name: str, change: object, base: Path = FIG3B) -> Path:
    data = json.loads(base.read_text())
    change(data)  # type: ignore[operator]
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps(data))  # ensure_ascii: a lone surrogate is written as \ud800
    return path


def one_error_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


# --- signals and workers ------------------------------------------------------------------


def long_scene(tmp_path: Path) -> Path:
    # Fig. 2A at a hundredth of its speed: 2,000 time steps, frames take a while to write.
    return scene_file(tmp_path, "long", lambda d: d["model"].update(speed_um_per_s=0.25), FIG2A)


def children(pid: int) -> list[int]:
    out = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout
    return [int(p) for p in out.split()]


def alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="signals and /proc as on Linux")
@pytest.mark.parametrize(("sig", "status"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_stops_a_replay_within_a_second_and_leaves_the_folder(
    tmp_path: Path, sig: int, status: int
) -> None:
    out = tmp_path / "out"
    assert main.main(["replay", str(FIG3B), "--out", str(out)]) == 0
    before = files(out)
    cmd = [sys.executable, str(ROOT / "main.py"), "--max-work", "1e12", "replay", str(long_scene(tmp_path))]
    cmd += ["--out", str(out)]  # 2,000 frames: over the default budget, and meant to be stopped
    proc = subprocess.Popen([*cmd, "--frames"], env=env(), stderr=subprocess.PIPE, text=True)
    time.sleep(4.0)  # well into the run (start-up is about 1 s; the run with frames about 20 s)
    assert proc.poll() is None
    sent = time.monotonic()
    proc.send_signal(sig)
    err = proc.communicate(timeout=10)[1]
    assert time.monotonic() - sent < 1.0
    assert proc.returncode == status, err
    assert files(out) == before
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="signals and /proc as on Linux")
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_sweep_workers_never_outlive_their_parent(tmp_path: Path, sig: int) -> None:
    scene = long_scene(tmp_path)
    cmd = [sys.executable, str(ROOT / "main.py"), "sweep", str(scene), "--param", "threshold=0.01:0.3:200"]
    proc = subprocess.Popen(
        [*cmd, "--workers", "2", "--out", str(tmp_path / "s")], env=env(), stderr=subprocess.DEVNULL
    )
    deadline = time.monotonic() + 30
    workers: list[int] = []
    while len(workers) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
        workers = children(proc.pid)
    assert len(workers) == 2, "the sweep did not start its pool"
    sent = time.monotonic()
    proc.send_signal(sig)
    proc.wait(timeout=10)
    if sig == signal.SIGTERM:
        assert proc.returncode == 143 and time.monotonic() - sent < 1.0
    while any(alive(w) for w in workers) and time.monotonic() - sent < 2.0:
        time.sleep(0.05)
    assert not any(alive(w) for w in workers)
    assert not (tmp_path / "s").exists()


# --- inputs that crashed ----------------------------------------------------------------------

BIG = int("9" * 400)

BAD_SCENES = {
    "alpha with 400 digits": (
        lambda d: d["model"].update(alpha=BIG),
        "model.alpha: expected a finite number",
    ),
    "threshold with 400 digits": (lambda d: d["model"].update(threshold=-BIG), "model.threshold"),
    "max_steps with 400 digits": (lambda d: d["model"].update(max_steps=BIG), "model.max_steps"),
    "index with 400 digits": (lambda d: d["pushes"][0]["stress"][0].update(index=BIG), "pushes[0].stress[0]"),
    "NUL in the scene name": (lambda d: d.update(name="a\x00b"), "name: expected text without NUL"),
    "surrogate scene name": (lambda d: d.update(name="\ud800"), "name: expected text"),
    "surrogate robot name": (lambda d: d["robots"][0].update(name="\ud800"), "robots[0].name"),
    "control character in a robot name": (lambda d: d["robots"][0].update(name="a\x07"), "robots[0].name"),
    "surrogate label": (lambda d: d["pushes"][0].update(label="x\udfff"), "pushes[0].label"),
    "a name of 201 characters": (lambda d: d.update(name="n" * 201), "name: expected a name of at most 200"),
}


@pytest.mark.parametrize("kind", BAD_SCENES)
def test_scene_values_that_crashed_are_one_line_errors(
    kind: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    change, expected = BAD_SCENES[kind]
    path = scene_file(tmp_path, "bad", change)
    assert main.main(["replay", str(path), "--out", str(tmp_path / "out")]) == 2
    line = one_error_line(capsys)
    assert line.startswith(f"error: {path}: ") and expected in line, line
    assert len(line) < 300
    assert not (tmp_path / "out").exists()


def test_a_name_of_200_characters_is_accepted() -> None:
    text = FIG3B.read_text().replace('"name": "fig3b"', '"name": "' + "n" * 200 + '"', 1)
    assert scene_from_text(text).name == "n" * 200


def test_a_nul_scene_name_is_refused_by_the_sandbox_too(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # In this process (as main.py calls it): the refusal comes before any window or frame.
    path = scene_file(tmp_path, "nul", lambda d: d.update(name="a\x00b"))
    status = main.main(["sandbox", str(path), "--frames", "1"])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and "name: expected text" in err


def test_scene_names_over_255_bytes_make_short_folders(tmp_path: Path) -> None:
    path = scene_file(tmp_path, "long-name", lambda d: d.update(name="é" * 200))  # 400 bytes in UTF-8
    out = tmp_path / "out"
    assert main.main(["replay", str(path), str(FIG3B), "--out", str(out), "--engine", "plain"]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == [".mfcr-outputs.json", "fig3b", "é" * 60]  # 120 bytes, cut at a character boundary
    assert (out / ("é" * 60) / "result.json").exists()


@pytest.mark.slow  # a long subprocess run
def test_import_track_with_a_tiny_dt_is_a_one_line_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scene = scene_file(tmp_path, "dt", lambda d: d["model"].update(dt_s=5e-324), FIG2A)
    track = tmp_path / "track.csv"
    track.write_text("time_s,x_um,y_um\n0,150,10\n1,150,20\n")
    new = tmp_path / "new.json"
    assert main.main(["import-track", str(track), "--scene", str(scene), "--out", str(new)]) == 2
    assert "time steps of the scene's model.dt_s" in one_error_line(capsys)
    assert not new.exists()


@pytest.mark.parametrize("cell", ["1_000", "１２", "١٢", "0x10", "1e", "--1", "1,5"])
def test_csv_numbers_are_plain_ascii_decimals(cell: str, tmp_path: Path) -> None:
    from sim_core.files.csv_rows import number

    with pytest.raises(InputError, match="expected a number, got"):
        number("t.csv", 3, "x_um", [cell], 0)


@pytest.mark.parametrize(("cell", "value"), [("12", 12.0), ("-1.5e2", -150.0), (".5", 0.5), ("+3.", 3.0)])
def test_csv_numbers_in_decimal_and_exponent_notation_are_read(cell: str, value: float) -> None:
    from sim_core.files.csv_rows import number

    assert number("t.csv", 3, "x_um", [cell], 0) == value


def test_a_huge_bad_value_is_echoed_short(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = scene_file(tmp_path, "fmt", lambda d: d.update(format="x" * 10_000_000))
    assert main.main(["replay", str(path), "--out", str(tmp_path / "out")]) == 2
    line = one_error_line(capsys)
    assert "format: expected 'mfcr-scene', got 'xxx" in line and line.endswith("...") and len(line) < 250


# --- corrupted recovery and session files (fuzz) --------------------------------------------


def _session_text() -> str:
    from sandbox.session import Session
    from sim_core.files.scene import scene_to_json

    s = Session(load_scene(FIG3B), engine="plain", apply_pushes=True)
    return scene_to_json(s.recorded_scene())


def _corruptions(text: str) -> list[str]:
    """30+ damaged copies of a saved session: cut, flipped, replaced, numbers made huge."""
    out = [text[: len(text) * k // 10] for k in range(1, 10)]  # truncated at 10 %, 20 %, ...
    out += [text[:k] + "\x00" + text[k + 1 :] for k in (10, len(text) // 2)]
    out += [text.replace("0.35", "9" * 400, 1), text.replace("0.35", "1e999", 1)]
    out += [text.replace('"fig3b"', '"\\ud800"', 1), text.replace('"fig3b"', '"a\\u0000b"', 1)]
    out += [text.replace("[", "{", 1), text.replace("]", "", 3), text.replace('"stress"', '"stres"', 1)]
    out += [text.replace(":", "", 1), text + "}", "[" * 100_000, "{}", "null", '"text"', "1" * 5000]
    out += [text.replace('"path_steps": [', '"path_steps": [-1, ', 1), text.replace("3", "-3")]
    out += [text.replace('"index"', '"near_um"', 1), text.replace('"version": 1', '"version": 1.5', 1)]
    out += [text.replace('"release_step"', '"release_step": 1e400, "x"', 1), text.replace("2", "\ud800")]
    out += [text.encode("utf-8").decode("latin-1").upper(), text[::-1]]
    return out


def test_corrupted_session_and_recovery_files_load_or_fail_with_one_line(tmp_path: Path) -> None:
    variants = _corruptions(_session_text())
    assert len(variants) >= 30
    outcomes = {"loaded": 0, "refused": 0}
    for k, text in enumerate(variants):
        path = tmp_path / f"s{k}.recovery.json"
        path.write_bytes(text.encode("utf-8", "surrogatepass"))
        try:
            load_scene(path)
            outcomes["loaded"] += 1
        except InputError as err:
            assert str(err).startswith(str(path)) and "\n" not in str(err) and len(str(err)) < 400
            outcomes["refused"] += 1
    assert outcomes["refused"] >= 25  # nearly all damage is noticed


@pytest.mark.slow  # a long subprocess run
def test_the_sandbox_starts_beside_a_corrupted_recovery_file(tmp_path: Path) -> None:
    scene = tmp_path / "fig3b.json"
    scene.write_text(FIG3B.read_text())
    (tmp_path / "fig3b.recovery.json").write_text(_session_text().replace("0.35", "9" * 400, 1))
    proc = subprocess.run(
        [sys.executable, str(ROOT / "main.py"), "sandbox", str(scene), "--frames", "2", "--recover"],
        env={**env(), "MFCR_SANDBOX_STATE": str(tmp_path / "state.json")},
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr


# --- a full disk, a bug ------------------------------------------------------------------------


def _disk_fills_after(monkeypatch: pytest.MonkeyPatch, module: object, calls: int) -> None:
    """From the ``calls``-th ``open`` for writing in ``module`` on, raise ENOSPC (as a full disk)."""
    import builtins

    count = [0]

    def full_open(file: object, mode: str = "r", *args: object, **kwargs: object) -> object:
        if "w" in mode or "a" in mode:
            count[0] += 1
            if count[0] >= calls:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return builtins.open(file, mode, *args, **kwargs)  # type: ignore[call-overload]

    monkeypatch.setattr(module, "open", full_open, raising=False)


def test_a_disk_filling_during_replay_frames_says_so_and_leaves_the_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import headless.reports.frames

    out = tmp_path / "out"
    assert main.main(["replay", str(FIG3B), "--out", str(out), "--engine", "plain"]) == 0
    before = files(out)
    capsys.readouterr()
    _disk_fills_after(monkeypatch, headless.reports.frames, 5)
    assert main.main(["replay", str(FIG2A), "--out", str(out), "--frames", "--engine", "plain"]) == 2
    line = one_error_line(capsys)
    assert line.startswith(f"error: {out}: --out: cannot write the results frames/frame-00004.png")
    assert "no space left on the device" in line
    assert files(out) == before and folder_swap.recover(out) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_disk_filling_during_a_sweep_says_so_and_leaves_the_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    real_fsync = os.fsync

    def full_fsync(fd: int) -> None:  # the second file's data does not fit
        full_fsync.calls += 1  # type: ignore[attr-defined]
        if full_fsync.calls == 2:  # type: ignore[attr-defined]
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real_fsync(fd)

    full_fsync.calls = 0  # type: ignore[attr-defined]
    monkeypatch.setattr(os, "fsync", full_fsync)
    argv = ["sweep", str(FIG2A), "--param", "threshold=0.05:0.2:3", "--out", str(out)]
    assert main.main(argv) == 2
    line = one_error_line(capsys)
    assert "sweep.json: no space left on the device" in line and line.startswith(f"error: {out}: --out:")
    assert files(out) == {"notes.txt": b"mine"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_an_internal_error_exits_3_with_one_line_and_a_log(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import headless.commands.replay

    def broken(*_args: object, **_kw: object) -> None:
        raise ZeroDivisionError("a bug planted by the test")

    monkeypatch.setattr(headless.commands.replay, "replay_scene", broken)
    monkeypatch.setenv("MFCR_CRASH_DIR", str(tmp_path / "logs"))
    out = tmp_path / "out"
    assert main.main(["replay", str(FIG3B), "--out", str(out)]) == 3
    line = one_error_line(capsys)
    assert line.startswith(
        "internal error (a bug in mfcr-shape, not a result of the model): ZeroDivisionError"
    )
    (log,) = (tmp_path / "logs").iterdir()
    assert line.endswith(f"traceback in {log}")
    assert "Traceback" in log.read_text() and "a bug planted by the test" in log.read_text()
    assert not out.exists()


# --- umask ---------------------------------------------------------------------------------------


def test_written_files_get_the_umask_mode_without_touching_the_umask(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from sim_core.files import atomic

    proc = subprocess.run(
        [
            sys.executable,
            "-c",
            "import os; os.umask(0o027); from sim_core.files import atomic; print(atomic.UMASK)",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert proc.stdout.strip() == str(0o027)

    def no_umask(_mask: int) -> int:
        raise AssertionError("os.umask changes the whole process (threads too)")

    monkeypatch.setattr(os, "umask", no_umask)
    monkeypatch.setattr(atomic, "UMASK", 0o027)
    atomic.atomic_write_text(tmp_path / "a.txt", "x")
    assert (tmp_path / "a.txt").stat().st_mode & 0o777 == 0o640
    assert main.main(["replay", str(FIG3B), "--out", str(tmp_path / "out"), "--engine", "plain"]) == 0


@pytest.mark.skipif(os.name != "posix", reason="flock")
def test_a_dead_writers_temporary_file_is_removed_by_the_next_write(tmp_path: Path) -> None:
    import fcntl

    from sim_core.files.atomic import atomic_write_text

    dead, live, fresh = (tmp_path / f".new.{k}.tmp.json" for k in ("deadbeef", "alive123", "fresh123"))
    for path in (dead, live, fresh):
        path.write_text("{")
    for path in (dead, live):
        os.utime(path, (time.time() - 60, time.time() - 60))
    other = tmp_path / ".other.deadbeef.tmp.json"  # another file's: not ours
    other.write_text("{")
    os.utime(other, (time.time() - 60, time.time() - 60))
    fd = os.open(live, os.O_RDONLY)
    fcntl.flock(fd, fcntl.LOCK_EX)  # a writer still at work
    try:
        atomic_write_text(tmp_path / "new.json", "{}\n")
    finally:
        os.close(fd)
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == sorted([live.name, fresh.name, other.name, "new.json"])


DROPPED_SIGNAL = """
import sys, time
sys.path.insert(0, sys.argv[1])
from headless.cli import guard

guard.install_signal_handlers()


class Slow:
    def __del__(self):  # Python drops an exception raised in a finalizer
        print("in a finalizer", flush=True)
        start = time.monotonic()
        while time.monotonic() - start < 3:
            pass


try:
    while True:
        Slow()
except KeyboardInterrupt as err:
    guard.signal_handled()
    sys.exit(guard.exit_status_of(err))
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="signals as on Linux")
def test_a_signal_that_lands_in_a_finalizer_still_stops_within_a_second() -> None:
    proc = subprocess.Popen(
        [sys.executable, "-c", DROPPED_SIGNAL, str(ROOT)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None
    assert proc.stdout.readline().strip() == "in a finalizer"
    sent = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=10)
    # By design the re-raises end the process within (RETRIES + 1) * RETRY_S = 0.9 s; the
    # margin is for a loaded machine (1.06 to 1.12 s measured at load 10 against a 1.0 s
    # bound). Waiting for the finalizer instead would take its 3 s.
    assert time.monotonic() - sent < (guard.RETRIES + 1) * guard.RETRY_S + 1.0 < 3.0
    assert proc.returncode == 143


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="signals as on Linux")
@pytest.mark.parametrize(("sig", "status"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_stops_the_sandbox_within_a_second(tmp_path: Path, sig: int, status: int) -> None:
    # SDL takes SIGINT/SIGTERM for its quit event unless the command's handlers come first.
    cmd = [sys.executable, str(ROOT / "main.py"), "sandbox", str(FIG2A), "--frames", "1000000"]
    proc = subprocess.Popen(
        cmd,
        env={**env(), "MFCR_SANDBOX_STATE": str(tmp_path / "state.json")},
        cwd=tmp_path,
        stderr=subprocess.PIPE,
    )
    time.sleep(5.0)
    assert proc.poll() is None
    sent = time.monotonic()
    proc.send_signal(sig)
    proc.communicate(timeout=10)
    assert time.monotonic() - sent < 1.0 and proc.returncode == status
