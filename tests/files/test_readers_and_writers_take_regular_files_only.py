"""File safety: a single-file output is written only over a regular file or nothing; every
reader takes regular files only and never blocks; images are bounded by their header before
they are decoded; shipped scenes and rods are found by name (issue 20)."""

from __future__ import annotations

import os
import stat
import struct
import subprocess
import sys
import threading
import warnings
import zlib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import mfcr_cli
from sim_core.errors import InputError
from sim_core.files.assets import RODS_DIR, SCENES_DIR
from sim_core.files.atomic import NotARegularFileError, atomic_write_text
from sim_core.files.named import resolve_rod_path, resolve_scene_path
from sim_core.files.scene import load_scene
from sim_core.files.track_csv import read_track
from sim_core.files.userfile import read_user_text
from tests.conftest import ROOT

SHIPPED = ", ".join(sorted(p.stem for p in SCENES_DIR.glob("*.json")))
TRACK = "time_s,x_um,y_um\n0,150,10\n1,150,40\n"


def main(capsys: pytest.CaptureFixture[str], *argv: str | Path) -> tuple[int, str]:
    """Run a command in process: its exit status and its stderr (one line expected)."""
    capsys.readouterr()
    status = mfcr_cli.main([str(a) for a in argv])
    return status, capsys.readouterr().err


# --- what may stand where a single file is written ------------------------------------


def _fifo(path: Path) -> None:
    os.mkfifo(path)


def _link_to_file(path: Path) -> None:
    (path.parent / "real.json").write_text("the user's file")
    path.symlink_to(path.parent / "real.json")


def _link_to_null(path: Path) -> None:
    path.symlink_to("/dev/null")  # refused from the link itself: /dev/null is never opened


def _folder(path: Path) -> None:
    path.mkdir()
    (path / "inside.txt").write_text("mine")


def _device(path: Path) -> None:
    try:
        os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, 3))  # a null device of our own
    except PermissionError:
        pytest.skip("making a device node needs root")


NOT_FILES: dict[str, tuple[Callable[[Path], None], str]] = {
    "fifo": (_fifo, "a FIFO"),
    "link-to-a-file": (_link_to_file, "a symbolic link"),
    "link-to-dev-null": (_link_to_null, "a symbolic link"),
    "folder": (_folder, "a folder"),
    "device": (_device, "a character device"),
}


def _snapshot(path: Path) -> tuple[int, str, str]:
    """What stands at ``path``: its type, its link target, its content (a regular file's)."""
    st = os.lstat(path)
    link = os.readlink(path) if stat.S_ISLNK(st.st_mode) else ""
    real = path.parent / "real.json"
    return stat.S_IFMT(st.st_mode), link, real.read_text() if real.exists() else ""


@pytest.mark.parametrize("kind", sorted(NOT_FILES))
def test_the_atomic_writer_refuses_anything_but_a_regular_file(tmp_path, kind) -> None:
    make, found = NOT_FILES[kind]
    target = tmp_path / "out.json"
    make(target)
    before = _snapshot(target)
    listing = sorted(os.listdir(tmp_path))
    with pytest.raises(NotARegularFileError) as info:
        atomic_write_text(target, "{}")
    assert str(info.value) == f"{target}: expected a regular file or a new name, found {found}"
    assert isinstance(info.value, OSError)  # the sandbox's "cannot write" handlers report it too
    assert _snapshot(target) == before
    assert sorted(os.listdir(tmp_path)) == listing  # no temporary file left beside it


def test_the_atomic_writer_writes_over_a_regular_file_and_a_new_name(tmp_path) -> None:
    old = tmp_path / "old.json"
    old.write_text("before")
    atomic_write_text(old, "after")
    atomic_write_text(tmp_path / "new.json", "made")
    assert (old.read_text(), (tmp_path / "new.json").read_text()) == ("after", "made")


@pytest.mark.parametrize("kind", sorted(NOT_FILES))
def test_import_track_out_is_refused_in_one_line_before_any_work(tmp_path, capsys, kind) -> None:
    make, found = NOT_FILES[kind]
    track = tmp_path / "t.csv"
    track.write_text(TRACK)
    out = tmp_path / "new.json"
    make(out)
    before = _snapshot(out)
    status, err = main(capsys, "import-track", track, "--scene", SCENES_DIR / "fig2a.json", "--out", out)
    assert (status, err) == (
        2,
        f"error: {out}: --out: expected a regular file or a new name, found {found}\n",
    )
    assert _snapshot(out) == before


@pytest.mark.parametrize("command", ["trace", "track", "synth"])
def test_trace_track_and_synth_refuse_a_fifo_out_before_reading_anything(tmp_path, capsys, command) -> None:
    out = tmp_path / "out.mp4"
    os.mkfifo(out)
    missing = tmp_path / "no-such-image.png"  # never read: the --out check comes first
    argv = {
        "trace": ["trace", missing, "--out", out],
        "track": ["track", missing, "--scene", "nosuch", "--point", "150,10", "--out", out],
        "synth": ["synth", "nosuch", "--out", out],
    }[command]
    status, err = main(capsys, *argv)
    assert (status, err) == (2, f"error: {out}: --out: expected a regular file or a new name, found a FIFO\n")
    assert stat.S_ISFIFO(os.lstat(out).st_mode)


# --- readers: regular files only, never blocking ------------------------------------------


def never_blocks(read: Callable[[], object], fifo: Path) -> BaseException:
    """Run ``read`` (which must raise) in a thread; if it blocks on ``fifo``, open the FIFO's
    other end so the thread ends, and fail."""
    caught: list[BaseException] = []

    def run() -> None:
        try:
            read()
        except BaseException as err:  # handed to the test below
            caught.append(err)

    worker = threading.Thread(target=run, daemon=True)
    worker.start()
    worker.join(10)
    if worker.is_alive():
        fd = os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)  # a reader is waiting: let it go
        os.close(fd)
        worker.join(10)
        pytest.fail(f"reading {fifo} blocked")
    assert caught, "the read of a FIFO succeeded"
    return caught[0]


def _readers() -> dict[str, tuple[Callable[[Path], object], str]]:
    from observe.images import read_still
    from observe.video import open_video
    from sim_core.files.csv_shapes import read_shapes

    return {
        "scene": (load_scene, "a scene file (JSON)"),
        "track": (read_track, "a CSV file"),
        "shapes": (read_shapes, "a CSV file (header x_um,y_um)"),
        "rod": (lambda p: read_user_text(p, "a rod parameter file (JSON)"), "a rod parameter file (JSON)"),
        "image": (read_still, "an image (PNG, JPEG or TIFF)"),
        "video": (open_video, "a video (MP4/AVI, TIFF stack, folder of images) or an image"),
    }


@pytest.mark.parametrize("reader", ["scene", "track", "shapes", "rod", "image", "video"])
@pytest.mark.parametrize("suffix", [".json", ".png", ".tif", ".mp4"])
def test_every_reader_refuses_a_fifo_at_once(tmp_path, reader, suffix) -> None:
    read, kind = _readers()[reader]
    fifo = tmp_path / f"pipe{suffix}"
    os.mkfifo(fifo)
    err = never_blocks(lambda: read(fifo), fifo)
    assert isinstance(err, InputError)
    assert str(err) == f"{fifo}: expected {kind}, found a FIFO"


def test_a_reader_follows_a_link_to_a_regular_file_and_refuses_a_link_to_a_device(tmp_path) -> None:
    real = tmp_path / "t.csv"
    real.write_text(TRACK)
    (tmp_path / "link.csv").symlink_to(real)
    assert read_track(tmp_path / "link.csv").time_s == (0.0, 1.0)
    (tmp_path / "null.csv").symlink_to("/dev/null")  # stat'ed, never opened
    with pytest.raises(InputError) as info:
        read_track(tmp_path / "null.csv")
    assert str(info.value) == f"{tmp_path / 'null.csv'}: expected a CSV file, found a character device"


def test_a_fifo_put_in_place_after_the_check_is_refused_once_open(tmp_path, monkeypatch) -> None:
    # The race the second check closes: stat sees a file, open finds a FIFO (opened without
    # blocking, then fstat'ed). Injected by letting the first stat see a regular file.
    from sim_core.files import userfile

    fifo = tmp_path / "s.json"
    os.mkfifo(fifo)
    real_stat = os.stat
    plain = tmp_path / "plain.json"
    plain.write_text("{}")
    monkeypatch.setattr(userfile.os, "stat", lambda p, *a: real_stat(plain) if p == fifo else real_stat(p))
    err = never_blocks(lambda: read_user_text(fifo, "a scene file (JSON)"), fifo)
    assert str(err) == f"{fifo}: expected a scene file (JSON), found a FIFO"


def test_a_file_that_grows_past_the_cap_while_it_is_read_is_refused(tmp_path, monkeypatch) -> None:
    # stat and fstat see the 10 bytes it had; by the read it holds 30, over a cap of 20.
    from sim_core.files import userfile

    path = tmp_path / "s.json"
    path.write_text("[" + "0," * 14 + "0]")  # 31 bytes
    real_stat, real_fstat = os.stat, os.fstat

    def small(st: os.stat_result) -> os.stat_result:
        return os.stat_result((st.st_mode, *tuple(st)[1:6], 10, *tuple(st)[7:]))

    monkeypatch.setattr(userfile.os, "stat", lambda p, *a: small(real_stat(p)) if p == path else real_stat(p))
    monkeypatch.setattr(userfile.os, "fstat", lambda fd: small(real_fstat(fd)))
    with pytest.raises(InputError) as info:
        read_user_text(path, "a scene file (JSON)", max_mb=2e-5)
    assert str(info.value) == f"{path}: the file grew past the cap of 2e-05 MB while it was read"
    # Under a cap it fits: read whole, not cut at 10 bytes.
    assert read_user_text(path, "a scene file (JSON)", max_mb=1) == "[" + "0," * 14 + "0]"


def test_the_sandbox_does_not_block_on_a_scene_whose_image_is_a_fifo(tmp_path) -> None:
    import json

    os.mkfifo(tmp_path / "micrograph.png")
    data = json.loads((SCENES_DIR / "fig2a.json").read_text())
    data["image"] = {"path": "micrograph.png", "um_per_px": 1.0}
    scene = tmp_path / "s.json"
    scene.write_text(json.dumps(data))
    env = {**os.environ, "SDL_VIDEODRIVER": "dummy", "SDL_AUDIODRIVER": "dummy"}
    env["MFCR_SANDBOX_STATE"] = str(tmp_path / "state.json")
    proc = subprocess.run(
        [sys.executable, str(ROOT / "main.py"), "sandbox", str(scene), "--frames", "3"],
        capture_output=True,
        text=True,
        timeout=120,  # it blocked forever before
        env=env,
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr


# --- images: the input cap and a pixel budget from the header -------------------------------


def png_declaring(cols: int, rows: int) -> bytes:
    """A PNG whose header declares ``cols`` x ``rows`` grey pixels and whose data is a few bytes:
    a reader that decodes before checking the size would try to build the whole image."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", cols, rows, 8, 0, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(b"\0" * 64))
        + chunk(b"IEND", b"")
    )


def tiff_declaring(path: Path, cols: int, rows: int) -> None:
    """A 300-byte TIFF whose tags declare ``cols`` x ``rows`` pixels."""
    import tifffile

    tifffile.imwrite(path, np.zeros((64, 64), np.uint8), compression="zlib")
    with tifffile.TiffFile(path, mode="r+b") as tif:
        tif.pages[0].tags["ImageWidth"].overwrite(cols)
        tif.pages[0].tags["ImageLength"].overwrite(rows)


def test_the_pixel_budget_at_its_edge() -> None:
    from observe.images import MAX_FRAME_PX, check_frame_size

    assert MAX_FRAME_PX == 8192 * 8192
    check_frame_size("f.png", 8192, 8192)
    check_frame_size("f.png", 2**26, 1)
    with pytest.raises(InputError) as info:
        check_frame_size("f.png", 8192, 8193)
    assert str(info.value) == (
        "f.png: the image declares 8192 x 8193 px (67,117,056 pixels); expected at most 67,108,864 "
        "pixels per frame (8192 x 8192)"
    )


@pytest.mark.parametrize("suffix", [".png", ".tif"])
def test_an_image_declaring_20000_x_20000_px_is_refused_from_its_header(tmp_path, suffix) -> None:
    from observe.images import read_still
    from observe.video import open_video

    path = tmp_path / f"bomb{suffix}"
    if suffix == ".png":
        path.write_bytes(png_declaring(20000, 20000))
    else:
        tiff_declaring(path, 20000, 20000)
    assert path.stat().st_size < 1000
    for read in (read_still, open_video):
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # Pillow's bomb warning would be a second line on stderr
            with pytest.raises(InputError) as info:
                read(path)
        assert str(info.value) == (
            f"{path}: the image declares 20000 x 20000 px (400,000,000 pixels); expected at most "
            "67,108,864 pixels per frame (8192 x 8192)"
        )


def test_a_png_declaring_exactly_the_budget_passes_it_and_fails_at_decoding(tmp_path) -> None:
    from observe.images import read_still

    path = tmp_path / "edge.png"
    path.write_bytes(png_declaring(8192, 8192))  # within the budget: decoded, and found truncated
    with pytest.raises(InputError) as info:
        read_still(path)
    assert str(info.value).startswith(f"{path}: cannot decode the image (truncated or not an image?)")


def test_a_tiff_whose_strips_do_not_match_its_size_reads_without_log_lines(tmp_path, capfd) -> None:
    from observe.images import read_still

    path = tmp_path / "odd.tif"
    tiff_declaring(path, 64, 64000)  # within the budget; its one strip no longer covers the image
    capfd.readouterr()
    assert read_still(path).grey.shape == (64000, 64)  # tifffile pads what is missing
    assert capfd.readouterr().err == ""  # its "incorrect StripByteCounts count" lines are muted


def test_an_animated_png_is_refused_before_its_frames_are_decoded(tmp_path, monkeypatch) -> None:
    import imageio.v3 as iio
    from PIL import Image

    from observe.images import read_still

    path = tmp_path / "anim.png"
    frames = [Image.fromarray(np.full((16, 16), v, np.uint8)) for v in (0, 255)]
    frames[0].save(path, save_all=True, append_images=frames[1:])
    monkeypatch.setattr(iio, "imread", lambda *a, **k: pytest.fail("decoded"))
    with pytest.raises(InputError) as info:
        read_still(path)
    assert str(info.value) == f"{path}: expected one image, found an animation; use it as a video"


def test_images_obey_the_input_cap(tmp_path, monkeypatch) -> None:
    from observe.images import read_still

    path = tmp_path / "big.png"
    path.write_bytes(png_declaring(16, 16) + b"\0" * 200)
    with pytest.raises(InputError) as info:
        read_still(path, max_mb=1e-4)  # 100 bytes
    assert str(info.value) == (
        f"{path}: a file of 0.0 MB; expected an image (PNG, JPEG or TIFF) of at most 0.0001 MB "
        "(raise the cap with main.py --max-input-mb N)"
    )


@pytest.mark.parametrize("kind", ["mp4", "tiff-stack", "folder"])
def test_each_video_kind_checks_the_budget_before_decoding_a_frame(tmp_path, monkeypatch, kind) -> None:
    from observe import images, synth
    from observe.video import open_video

    frames = [np.full((16, 24), 40 * k, np.uint8) for k in range(3)]
    if kind == "mp4":
        path = tmp_path / "v.mp4"
        synth.write_mp4(path, frames, fps=10)
    elif kind == "tiff-stack":
        path = tmp_path / "v.tif"
        synth.write_tiff_stack(path, np.stack(frames), 1.0, fps=10)
    else:
        path = tmp_path / "frames"
        path.mkdir()
        for k, f in enumerate(frames):
            synth.write_png(path / f"f{k}.png", f)
    assert open_video(path).shape == (16, 24)  # 384 px: within a budget of 384
    monkeypatch.setattr(images, "MAX_FRAME_PX", 16 * 24 - 1)
    with pytest.raises(InputError, match=r"declares 24 x 16 px \(384 pixels\); expected at most 383 pixels"):
        open_video(path)


# --- shipped scenes and rods by name --------------------------------------------------------


def test_a_scene_name_is_the_shipped_scene_and_a_path_wins_over_it(tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert resolve_scene_path("fig2a") == SCENES_DIR / "fig2a.json"
    assert resolve_scene_path("fig3c.json") == SCENES_DIR / "fig3c.json"
    (tmp_path / "fig2a.json").write_text("{}")  # the user's own file of that name
    assert resolve_scene_path("fig2a.json") == Path("fig2a.json")
    assert resolve_rod_path("reference") == RODS_DIR / "reference.json"


@pytest.mark.parametrize("value", ["nosuch", "fig2", "sub/fig2a", "../scenes/fig2a", "fig2a.csv", ""])
def test_a_wrong_scene_name_lists_the_shipped_ones(tmp_path, monkeypatch, value) -> None:
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputError) as info:
        resolve_scene_path(value, "--scene")
    expected = f"{value!r}: file not found; expected a scene file (JSON) or one of {SHIPPED}"
    assert str(info.value) == f"command line: --scene: {expected}"


def _argv(command: str, scene: str, tmp_path: Path) -> list[str | Path]:
    out = tmp_path / "out"
    video = tmp_path / "v.tif"
    return {
        "replay": ["replay", scene, "--out", out],
        "sweep": ["sweep", scene, "--param", "alpha=0.2:0.5:2", "--out", out],
        "plan": ["plan", "--scene", scene, "--target", "P", "--out", out],
        "fit": ["fit", "--scene", scene, "--observed", tmp_path / "obs.csv", "--out", out],
        "synth": ["synth", scene, "--out", tmp_path / "v.mp4"],
        "compare": ["compare", video, "--scene", scene, "--um-per-px", "1", "--out", out],
        "import-track": ["import-track", tmp_path / "t.csv", "--scene", scene, "--out", tmp_path / "n.json"],
        "track": ["track", video, "--scene", scene, "--point", "150,10", "--out", tmp_path / "t.csv"],
        "sandbox": ["sandbox", scene, "--frames", "1"],
    }[command]


COMMANDS_WITH_A_SCENE = ["replay", "sweep", "synth", "sandbox"]  # the scene is positional
COMMANDS_WITH_A_SCENE_OPTION = ["plan", "fit", "compare", "import-track", "track"]  # --scene


@pytest.mark.parametrize("command", COMMANDS_WITH_A_SCENE + COMMANDS_WITH_A_SCENE_OPTION)
def test_every_command_taking_a_scene_lists_the_shipped_ones_for_a_wrong_name(
    tmp_path, capsys, monkeypatch, command
) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "t.csv").write_text(TRACK)
    status, err = main(capsys, *_argv(command, "nosuch", tmp_path))
    option = "--scene" if command in COMMANDS_WITH_A_SCENE_OPTION else "SCENE"
    assert (status, err) == (
        2,
        f"error: command line: {option}: 'nosuch': file not found; expected a scene file (JSON) or one of "
        f"{SHIPPED}\n",
    )
    assert sorted(os.listdir(tmp_path)) == ["t.csv"]  # nothing written


def test_replay_by_name_gives_the_result_of_the_shipped_file(tmp_path, capsys) -> None:
    assert main(capsys, "replay", "fig2a", "--out", tmp_path / "by-name")[0] == 0
    assert main(capsys, "replay", SCENES_DIR / "fig2a.json", "--out", tmp_path / "by-path")[0] == 0
    for name in ("result.json", "final.csv", "push-01.csv", "push-01.png"):
        assert (tmp_path / "by-name" / name).read_bytes() == (tmp_path / "by-path" / name).read_bytes()


def test_a_wrong_rod_name_lists_the_rods_there_are(tmp_path, capsys) -> None:
    rods = ", ".join(sorted(p.stem for p in RODS_DIR.glob("*.json")))
    status, err = main(
        capsys, "replay", "fig2a", "--out", tmp_path / "o", "--compare", "rod", "--rod", "nosuch"
    )
    assert (status, err) == (
        2,
        f"error: command line: --rod: 'nosuch': file not found; expected a rod parameter file (JSON) or one "
        f"of {rods}\n",
    )
    assert not (tmp_path / "o").exists()
