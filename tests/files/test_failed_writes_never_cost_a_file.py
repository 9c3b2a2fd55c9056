"""Failure injection for every writer: a failed write never costs the user a file.

Each writer is made to fail partway (the library call that writes the bytes
writes some of them, then raises as a full disk would), or just before its
file is published (``fsync`` or the rename raises). The promise checked is
the user's: the file that was there before is there unchanged, no temporary
file is left beside it, and where there was no file there is still none.
Staged output folders: a command that fails or is interrupted while writing
publishes nothing. The sandbox's recovery file: a failed write loses no push.
"""

from __future__ import annotations

import errno
import os
import stat
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import main
from sim_core.files.atomic import atomic_write_bytes, atomic_write_text, atomic_write_with
from sim_core.files.scene import load_scene, save_scene, scene_from_dict
from sim_core.model.runner import SceneResult, run_scene
from tests.builders import scene_dict
from tests.conftest import SCENES

SMALL = scene_dict(
    [{"name": "robot", "polyline_um": [[0, 0], [30, 0]]}],
    [
        {"stress": [{"index": 6, "path_um": [[30, 8]]}]},
        {"stress": [{"index": 0, "path_um": [[0, -5]]}]},
    ],
    name="small",
)
OLD = b"the user's earlier file\n"


def disk_full() -> OSError:
    return OSError(errno.ENOSPC, "No space left on device")


def listing(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def tree(folder: Path) -> dict[str, bytes] | None:
    """Every file under ``folder`` (relative path -> bytes), None if it does not exist."""
    if not folder.exists():
        return None
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def result() -> SceneResult:
    return run_scene(scene_from_dict(SMALL), keep_frames=True, engine="plain")


# --- injections: the library call that writes the bytes fails halfway --------------------


def _write_some(target: object, data: bytes) -> None:
    """Write ``data`` to a file name or into a file object (PNGs may be encoded in memory)."""
    if hasattr(target, "write"):
        target.write(data)  # type: ignore[attr-defined]
    else:
        Path(target).write_bytes(data)  # type: ignore[arg-type]


def half_then_fail_write_bytes(monkeypatch: pytest.MonkeyPatch) -> None:
    real = Path.write_bytes

    def write_bytes(self: Path, data: bytes) -> int:
        real(self, bytes(data[: len(data) // 2]))
        raise disk_full()

    monkeypatch.setattr(Path, "write_bytes", write_bytes)


def half_then_fail_pygame_save(monkeypatch: pytest.MonkeyPatch) -> None:
    import pygame

    def save(surface: object, name: object, *args: object) -> None:
        _write_some(name, b"\x89PNG\r\n\x1a\n half")
        raise pygame.error("disk full")

    monkeypatch.setattr(pygame.image, "save", save)


def half_then_fail_savefig(monkeypatch: pytest.MonkeyPatch) -> None:
    from matplotlib.figure import Figure

    def savefig(self: Figure, fname: str, *args: object, **kwargs: object) -> None:
        Path(fname).write_bytes(b"%PDF- half")
        raise disk_full()

    monkeypatch.setattr(Figure, "savefig", savefig)


def half_then_fail_pil_save(monkeypatch: pytest.MonkeyPatch) -> None:
    from PIL import Image

    def save(self: object, fp: str, *args: object, **kwargs: object) -> None:
        Path(fp).write_bytes(b"GIF89a half")
        raise disk_full()

    monkeypatch.setattr(Image.Image, "save", save)


def fail_fsync(monkeypatch: pytest.MonkeyPatch) -> None:
    def fsync(fd: int) -> None:
        raise OSError(errno.EIO, "Input/output error")

    monkeypatch.setattr(os, "fsync", fsync)


def fail_rename(monkeypatch: pytest.MonkeyPatch) -> None:
    def replace(src: object, dst: object) -> None:
        raise OSError(errno.EXDEV, "Invalid cross-device link")

    monkeypatch.setattr(os, "replace", replace)


# --- every writer: (file name, how to write it, how its bytes are written) -------------------


def _scene(path: Path, result: SceneResult) -> None:
    save_scene(result.scene, path)


def _json(path: Path, result: SceneResult) -> None:
    from headless.reports.export import write_result_json

    write_result_json(path, result)


def _final_csv(path: Path, result: SceneResult) -> None:
    from headless.reports.export import write_final_csv

    write_final_csv(path, result)


def _push_csv(path: Path, result: SceneResult) -> None:
    from headless.reports.export import write_push_csv

    write_push_csv(path, result, 1)


def _png(path: Path, result: SceneResult) -> None:
    from headless.cli.headless_env import init_headless_display

    init_headless_display()
    from headless.reports.snapshots import final_frame, framed_view, render, save_png

    save_png(path, render(framed_view(result), final_frame(result)))


def _figure(path: Path, result: SceneResult) -> None:
    from headless.reports.figure import save_figure, shape_figure

    save_figure(shape_figure(result), path.with_suffix(""), formats=("pdf",))


def _gif(path: Path, result: SceneResult) -> None:
    import pygame

    from headless.reports.frames import write_gif

    surfaces = [pygame.Surface((8, 8)) for _ in range(3)]
    for k, s in enumerate(surfaces):
        s.fill((80 * k, 0, 0))
    write_gif(path, surfaces, 0.1)


def _sandbox_state(path: Path, result: SceneResult) -> None:
    from sandbox.files import write_state

    write_state(path, {"scene": "fig2a.json"})
    if not path.exists() or b"fig2a" not in path.read_bytes():
        # The sandbox's own settings are best effort and swallow the error; raised
        # here so that the test can tell a write that did not happen.
        raise OSError("state not written")


WRITERS: dict[str, tuple[str, Callable[[Path, SceneResult], None], Callable[[pytest.MonkeyPatch], None]]] = {
    "scene": ("mine.json", _scene, half_then_fail_write_bytes),
    "result.json": ("result.json", _json, half_then_fail_write_bytes),
    "final.csv": ("final.csv", _final_csv, half_then_fail_write_bytes),
    "push.csv": ("push-02.csv", _push_csv, half_then_fail_write_bytes),
    "png": ("final.png", _png, half_then_fail_pygame_save),
    "figure": ("figure.pdf", _figure, half_then_fail_savefig),
    "gif": ("animation.gif", _gif, half_then_fail_pil_save),
    "sandbox-state": ("state.json", _sandbox_state, half_then_fail_write_bytes),
}


@pytest.mark.parametrize("injection", ["midway", "fsync", "rename"])
@pytest.mark.parametrize("writer", list(WRITERS))
def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, result: SceneResult, writer: str, injection: str
) -> None:
    name, write, midway = WRITERS[writer]
    target = tmp_path / name
    # It writes at all (else a failure proves nothing), and replaces an old file.
    write(target, result)
    assert target.stat().st_size > 0 and target.read_bytes() != OLD
    target.write_bytes(OLD)
    with monkeypatch.context() as m:
        {"midway": midway, "fsync": fail_fsync, "rename": fail_rename}[injection](m)
        with pytest.raises(Exception):  # noqa: B017 - each library raises its own kind
            write(target, result)
    assert target.read_bytes() == OLD
    assert listing(tmp_path) == [name]


@pytest.mark.parametrize("writer", list(WRITERS))
def test_a_failed_first_write_leaves_no_file_at_all(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, result: SceneResult, writer: str
) -> None:
    name, write, midway = WRITERS[writer]
    with monkeypatch.context() as m:
        midway(m)
        with pytest.raises(Exception):  # noqa: B017
            write(tmp_path / name, result)
    assert listing(tmp_path) == []


# --- the atomic writer itself --------------------------------------------------------------


def test_readers_see_the_old_file_until_the_new_one_is_complete(tmp_path: Path) -> None:
    target = tmp_path / "data.bin"
    target.write_bytes(OLD)
    seen: list[bytes] = []

    def writer(tmp: str) -> None:
        assert Path(tmp).parent == tmp_path  # beside the target: the rename stays on one disk
        assert Path(tmp).name != target.name and Path(tmp).suffix == ".bin"  # libraries pick by suffix
        # Hidden and named after the target: a listing or a glob (*.bin) meanwhile does not
        # pick it up as a result, and a user can tell what it was.
        assert Path(tmp).name.startswith(".data.")
        Path(tmp).write_bytes(b"new, ")
        seen.append(target.read_bytes())
        with open(tmp, "ab") as fh:
            fh.write(b"complete")
        seen.append(target.read_bytes())

    atomic_write_with(target, writer)
    assert seen == [OLD, OLD]
    assert target.read_bytes() == b"new, complete"
    assert listing(tmp_path) == ["data.bin"]


def test_an_interrupt_during_the_write_cleans_up_too(tmp_path: Path) -> None:
    target = tmp_path / "data.txt"
    target.write_bytes(OLD)

    def writer(tmp: str) -> None:
        Path(tmp).write_text("half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write_with(target, writer)
    assert target.read_bytes() == OLD and listing(tmp_path) == ["data.txt"]


def test_a_writer_that_removes_its_temporary_file_still_raises_its_own_error(tmp_path: Path) -> None:
    def writer(tmp: str) -> None:
        os.unlink(tmp)
        raise ValueError("the writer's own error")

    with pytest.raises(ValueError, match="own error"):
        atomic_write_with(tmp_path / "x.txt", writer)
    assert listing(tmp_path) == []


def test_written_files_get_the_mode_of_a_plain_open(tmp_path: Path) -> None:
    old = os.umask(0o022)
    try:
        atomic_write_bytes(tmp_path / "a.bin", b"\x00\x01")
        atomic_write_text(tmp_path / "b.txt", "µm\r\n")
        assert os.umask(0o022) == 0o022  # and the umask is as it was
    finally:
        os.umask(old)
    for name in ("a.bin", "b.txt"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o644
    assert (tmp_path / "a.bin").read_bytes() == b"\x00\x01"
    assert (tmp_path / "b.txt").read_bytes() == "µm\r\n".encode()  # UTF-8, newlines as given


def test_the_data_is_flushed_to_disk_before_the_rename(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    events: list[str] = []
    real_fsync, real_replace = os.fsync, os.replace
    monkeypatch.setattr(os, "fsync", lambda fd: (events.append("fsync"), real_fsync(fd))[1])
    monkeypatch.setattr(os, "replace", lambda a, b: (events.append("rename"), real_replace(a, b))[1])
    atomic_write_text(tmp_path / "x.txt", "data")
    assert events == ["fsync", "rename"]


# --- staged output folders -----------------------------------------------------------------


def _earlier_output(tmp_path: Path) -> Path:
    out = tmp_path / "out"
    assert main.main(["replay", str(SCENES / "fig2a.json"), "--out", str(out)]) == 0
    (out / "notes.txt").write_text("mine")
    return out


def _fail_on_call(n: int, monkeypatch: pytest.MonkeyPatch, exc: BaseException) -> None:
    """The ``n``-th PNG written (1-based) fails halfway."""
    import pygame

    real = pygame.image.save
    calls = [0]

    def save(surface: object, name: str, *args: object) -> None:
        calls[0] += 1
        if calls[0] == n:
            _write_some(name, b"\x89PNG half")
            raise exc
        real(surface, name, *args)

    monkeypatch.setattr(pygame.image, "save", save)


@pytest.mark.parametrize("failure", ["disk-full", "interrupt"])
def test_a_replay_failing_midway_publishes_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, failure: str
) -> None:
    out = _earlier_output(tmp_path)
    before = tree(out)
    exc = disk_full() if failure == "disk-full" else KeyboardInterrupt()
    with monkeypatch.context() as m:
        # fig3b has three pushes: the second PNG fails after result.json, the CSVs and one PNG.
        _fail_on_call(2, m, exc)
        try:
            code = main.main(["replay", str(SCENES / "fig3b.json"), "--out", str(out), "--figure"])
        except OSError:
            code = None
    assert code != 0
    assert tree(out) == before
    assert listing(tmp_path) == ["out"]  # no staging folder left beside it


def test_a_failing_first_replay_creates_no_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    with monkeypatch.context() as m:
        _fail_on_call(1, m, disk_full())
        try:
            code = main.main(["replay", str(SCENES / "fig2a.json"), "--out", str(tmp_path / "new" / "out")])
        except OSError:
            code = None
    assert code != 0
    # No output folder and nothing in it. (Since issue 11 the missing parent "new" may be
    # left behind, empty.)
    assert tree(tmp_path) == {} and not (tmp_path / "new" / "out").exists()


def _results(folder: Path) -> dict[str, bytes] | None:
    """``tree`` without the folder's manifest (which the manifest tests read themselves)."""
    from headless.output.folder_swap import MANIFEST

    found = tree(folder)
    return None if found is None else {k: v for k, v in found.items() if k != MANIFEST}


def test_staged_folder_publishes_only_after_a_clean_exit(tmp_path: Path) -> None:
    from headless.output.staging import staged_dir

    out = tmp_path / "out"
    with staged_dir(out, owner="replay") as tmp:
        for n in (1, 2, 3):
            (tmp / f"push-0{n}.csv").write_text(f"first run {n}")
    (out / "notes.txt").write_text("mine")
    (out / "push-07.csv").write_text("the user's, named like an output")
    before = tree(out)
    with pytest.raises(RuntimeError), staged_dir(out, owner="replay") as tmp:
        (tmp / "push-01.csv").write_text("new")
        raise RuntimeError("found late")
    assert tree(out) == before
    assert listing(tmp_path) == ["out"]
    with staged_dir(out, owner="replay") as tmp:
        (tmp / "push-01.csv").write_text("new")
        (tmp / "sub").mkdir()
        (tmp / "sub" / "f.txt").write_text("deep")
        assert tree(out) == before
    # Published: the new files; the user's files kept, even the one named like an output;
    # the first run's push-02/03, which this run of the same command does not write, gone.
    assert _results(out) == {
        "notes.txt": b"mine",
        "push-01.csv": b"new",
        "push-07.csv": b"the user's, named like an output",
        "sub/f.txt": b"deep",
    }
    assert listing(tmp_path) == ["out"]


def test_staged_folder_replaces_a_file_by_a_folder_and_back_and_cleans_stale_files_below(
    tmp_path: Path,
) -> None:
    from headless.output.staging import staged_dir

    out = tmp_path / "out"
    with staged_dir(out, owner="replay") as tmp:
        (tmp / "frames").mkdir()
        (tmp / "frames" / "push-09.csv").write_text("an output in a subfolder")
        (tmp / "only-outputs").mkdir()
        (tmp / "only-outputs" / "a.csv").write_text("gone with its folder")
    (out / "frames" / "keep.txt").write_text("mine")
    (out / "was-a-file").write_text("old file")
    (out / "was-a-folder").mkdir()
    (out / "was-a-folder" / "x").write_text("old")
    with staged_dir(out, owner="replay") as tmp:
        (tmp / "frames").mkdir()
        (tmp / "frames" / "push-01.csv").write_text("new")
        (tmp / "was-a-file").mkdir()
        (tmp / "was-a-file" / "inside").write_text("new folder")
        (tmp / "was-a-folder").write_text("new file")
    assert _results(out) == {
        "frames/keep.txt": b"mine",
        "frames/push-01.csv": b"new",
        "was-a-file/inside": b"new folder",
        "was-a-folder": b"new file",
    }
    assert not (out / "only-outputs").exists()  # it held only the first run's outputs


# --- the sandbox's recovery file -----------------------------------------------------------


def test_a_failing_recovery_write_loses_no_push(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from tests.sandbox.test_sandbox_driven_by_posted_events import drag, make_app, point_px, settle

    app = make_app(tmp_path)
    recovery = tmp_path / "mine.recovery.json"
    n = len(app.session.state.positions)
    x, y = point_px(app, n - 1)
    drag(app, (x, y), [(x, y - 60)])
    settle(app)
    first = recovery.read_bytes()
    assert len(load_scene(recovery).pushes) == 1

    real_replace = os.replace

    def replace(src: object, dst: object) -> None:
        if Path(dst) == recovery:
            raise disk_full()
        real_replace(src, dst)

    with monkeypatch.context() as m:
        m.setattr(os, "replace", replace)
        x, y = point_px(app, n // 2)
        drag(app, (x, y), [(x + 20, y + 40)])
        settle(app)
        assert "recovery" in app.message  # said on the status line, not a crash
    assert len(app.session.history) == 2  # the push itself is kept
    assert recovery.read_bytes() == first  # the older recovery file is intact
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []
    # The next push that can be written brings the file up to date with all three pushes.
    x, y = point_px(app, 3)
    drag(app, (x, y), [(x - 10, y - 30)])
    settle(app)
    recovered = load_scene(recovery)
    assert len(recovered.pushes) == 3
    assert np.array_equal(run_scene(recovered, engine="plain").state.positions, app.session.state.positions)


def test_the_output_folder_checks_name_the_problem(tmp_path: Path) -> None:
    from headless.output.staging import check_out_given, check_writable_dir
    from sim_core.errors import InputError
    from tests.readonly import unwritable_here

    def message(call: Callable[[], object]) -> str:
        with pytest.raises(InputError) as info:
            call()
        return str(info.value)

    for empty in ("", "  "):
        assert message(lambda e=empty: check_out_given(e)) == (
            "command line: --out: expected a folder path, got an empty string"
        )
    assert message(lambda: check_out_given("", "--dir", "a file name")) == (
        "command line: --dir: expected a file name, got an empty string"
    )
    check_out_given("out")  # a name is fine
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    found_file = f"{blocker}: --out: expected a folder, found a file"
    assert message(lambda: check_writable_dir(blocker)) == found_file
    deep = blocker / "deeper" / "out"
    assert message(lambda: check_writable_dir(deep, "--dir")) == (
        f"{deep}: --dir: expected a folder path, but {blocker} is a file"
    )
    # A folder that does not exist yet is staged in its nearest existing ancestor.
    assert check_writable_dir(tmp_path / "new" / "deeper") == tmp_path
    assert check_writable_dir(tmp_path) == tmp_path
    ro = tmp_path / "ro"
    ro.mkdir()
    with unwritable_here(ro):
        for target in (ro, ro / "new"):
            assert message(lambda t=target: check_writable_dir(t, "--dir")) == (
                f"{target}: --dir: expected a writable folder; {ro} is not writable"
            )


def test_an_unwritable_folder_is_refused_before_anything_runs(tmp_path: Path) -> None:
    import subprocess
    import sys

    from tests.conftest import ROOT
    from tests.readonly import read_only_for

    ro = tmp_path / "ro"
    ro.mkdir()
    code = (
        "import sys; from pathlib import Path; from headless.output.staging import check_writable_dir\n"
        "from sim_core.errors import InputError\n"
        "for p in (Path(sys.argv[1]), Path(sys.argv[1]) / 'new'):\n"
        "    try: check_writable_dir(p)\n"
        "    except InputError as e: print(e)\n"
    )
    with read_only_for(ro) as prefix:
        cmd = [*prefix, sys.executable, "-c", code, str(ro)]
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=60)
    lines = proc.stdout.splitlines()
    assert len(lines) == 2, (proc.stdout, proc.stderr)
    assert all(f"expected a writable folder; {ro} is not writable" in line for line in lines)
