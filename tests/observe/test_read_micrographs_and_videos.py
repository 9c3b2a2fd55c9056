"""Reading micrographs and videos: formats, bit depths, scale tags, frame times, bad files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from observe import synth
from observe.images import read_still
from observe.pixels import PixelMap
from observe.video import frame_rate, frame_times, open_video
from sim_core.errors import InputError


def test_pixel_map_by_hand() -> None:
    # 100 rows, 0.5 um/px, bottom-left pixel centre at (10, 20) um.
    m = PixelMap(0.5, 100, (10.0, 20.0))
    assert m.to_um(np.array([0.0, 99.0])).tolist() == [10.0, 20.0]  # bottom-left pixel
    assert m.to_um(np.array([4.0, 0.0])).tolist() == [12.0, 20.0 + 99 * 0.5]  # top row is high y
    pts = np.array([[3.25, 7.5], [0.0, 0.0]])
    assert np.allclose(m.to_px(m.to_um(pts)), pts)


def ramp(bits: int) -> np.ndarray:
    full = 255 if bits == 8 else 65535
    a = np.tile(np.linspace(0, full, 40), (30, 1))
    return np.round(a).astype(np.uint8 if bits == 8 else np.uint16)


@pytest.mark.parametrize("bits", [8, 16])
def test_png_grey_scaled_to_unit_range(tmp_path: Path, bits: int) -> None:
    synth.write_png(tmp_path / "r.png", ramp(bits))
    still = read_still(tmp_path / "r.png")
    assert still.bit_depth == bits
    assert still.grey.shape == (30, 40)
    assert still.grey[0, 0] == 0 and still.grey[0, -1] == pytest.approx(1.0)
    assert still.um_per_px is None


def test_colour_jpeg_becomes_luma(tmp_path: Path) -> None:
    import imageio.v3 as iio

    rgb = np.zeros((16, 16, 3), dtype=np.uint8)
    rgb[..., 1] = 200  # pure green: luma 0.7152 * 200 / 255
    iio.imwrite(tmp_path / "g.jpg", rgb, quality=100)
    grey = read_still(tmp_path / "g.jpg").grey
    assert np.allclose(grey, 0.7152 * 200 / 255, atol=0.02)


@pytest.mark.parametrize(("tags", "expected"), [("imagej", 0.25), ("standard", 0.25), ("none", None)])
def test_tiff_scale_tags(tmp_path: Path, tags: str, expected: float | None) -> None:
    synth.write_tiff(tmp_path / "s.tif", ramp(16), 0.25, tags)
    still = read_still(tmp_path / "s.tif")
    assert still.bit_depth == 16
    assert still.um_per_px == (pytest.approx(expected) if expected else None)


def test_tiff_editor_dpi_is_not_a_scale(tmp_path: Path) -> None:
    import tifffile

    tifffile.imwrite(tmp_path / "d.tif", ramp(8), resolution=(72, 72), resolutionunit=2)
    assert read_still(tmp_path / "d.tif").um_per_px is None
    tifffile.imwrite(tmp_path / "e.tif", ramp(8), resolution=(2540, 2540), resolutionunit=2)
    assert read_still(tmp_path / "e.tif").um_per_px == pytest.approx(10.0)  # 25400 um / 2540 px


def frames(n: int) -> list[np.ndarray]:
    return [np.full((32, 48), 10 * k, dtype=np.uint8) for k in range(n)]


def test_mp4_frames_and_rate(tmp_path: Path) -> None:
    synth.write_mp4(tmp_path / "v.mp4", frames(7), fps=5)
    v = open_video(tmp_path / "v.mp4")
    assert (v.kind, v.n_frames, v.shape, v.fps) == ("ffmpeg", 7, (32, 48), 5.0)
    got = [float(np.median(g)) * 255 for _, g in v.frames()]
    assert np.allclose(got, [10 * k for k in range(7)], atol=2)
    assert float(np.median(v.frame(3))) * 255 == pytest.approx(30, abs=2)
    assert frame_times(v.n_frames, frame_rate(v, None))[-1] == pytest.approx(6 / 5)
    assert frame_rate(v, 100.0) == 100.0  # --fps wins over the file's rate


def test_tiff_stack_interval_and_scale(tmp_path: Path) -> None:
    synth.write_tiff_stack(tmp_path / "s.tif", np.stack(frames(4)), 0.5, fps=20)
    v = open_video(tmp_path / "s.tif")
    assert (v.kind, v.n_frames, v.fps, v.um_per_px) == ("tiff", 4, pytest.approx(20.0), 0.5)
    assert float(v.frame(2)[0, 0]) * 255 == pytest.approx(20)


def test_folder_in_number_order(tmp_path: Path) -> None:
    for k, f in enumerate(frames(12)):
        synth.write_png(tmp_path / f"img_{k}.png", f)
    v = open_video(tmp_path)
    assert v.n_frames == 12
    assert [round(float(g[0, 0]) * 255) for _, g in v.frames()] == [10 * k for k in range(12)]
    with pytest.raises(InputError, match="no frame rate; give --fps"):
        frame_rate(v, None)


def test_bad_files(tmp_path: Path) -> None:
    synth.write_png(tmp_path / "ok.png", ramp(8))
    data = (tmp_path / "ok.png").read_bytes()
    (tmp_path / "cut.png").write_bytes(data[: len(data) // 2])
    (tmp_path / "empty.png").write_bytes(b"")
    (tmp_path / "text.png").write_text("hello")
    synth.write_mp4(tmp_path / "v.mp4", frames(5), fps=5)
    mp4 = (tmp_path / "v.mp4").read_bytes()
    (tmp_path / "cut.mp4").write_bytes(mp4[: len(mp4) // 2])
    (tmp_path / "empty.mp4").write_bytes(b"")
    cases = {
        "missing.png": "file not found",
        "empty.png": "empty file",
        "cut.png": "cannot decode the image",
        "text.png": "cannot decode the image",
        "cut.mp4": "cannot decode the video",
        "empty.mp4": "empty file",
    }
    for name, message in cases.items():
        with pytest.raises(InputError, match=message) as err:
            open_video(tmp_path / name)
        assert str(err.value).startswith(str(tmp_path / name))
        assert "\n" not in str(err.value)
