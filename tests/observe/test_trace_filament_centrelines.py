"""``trace``: filaments of generated micrographs against their analytic centrelines."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import main
from observe import synth
from observe.images import to_grey
from observe.trace import find_filaments
from sim_core.files.scene import load_scene
from sim_core.studies.metrics import shape_distance

ARC = synth.arc((160.0, 200.0), 120.0, 30.0, 150.0)
SINE = synth.sine((30.3, 128.6), 260.0, 30.0, 1.0)
SHAPE = (256, 320)


def end_errors(found: np.ndarray, truth: np.ndarray) -> float:
    """Worst end error, px, whichever way round the centreline was listed."""
    a = max(np.hypot(*(found[0] - truth[0])), np.hypot(*(found[-1] - truth[-1])))
    b = max(np.hypot(*(found[0] - truth[-1])), np.hypot(*(found[-1] - truth[0])))
    return float(min(a, b))


@pytest.mark.parametrize("bright", [True, False])
@pytest.mark.parametrize("bits", [8, 16])
@pytest.mark.parametrize("truth", [ARC, SINE], ids=["arc", "sine"])
def test_centreline_within_half_a_pixel(bright: bool, bits: int, truth: np.ndarray) -> None:
    look = synth.Look(bright=bright, bits=bits, debris=10, scale_bar_um=40, illumination=0.3)
    for seed in (1, 2):
        grey, _ = to_grey(synth.render(SHAPE, [truth], look, 0.5, seed), "x")
        result = find_filaments(grey)
        assert result.polarity == ("bright" if bright else "dark")
        assert len(result.filaments) == 1, [c.reason for c in result.rejected]
        line = result.filaments[0].centreline_px
        assert shape_distance(line, truth, 1.0).mean_um < 0.5  # px here: the lines are in px
        assert end_errors(line, truth) < 2.0


def test_noise_alone_is_worse_but_still_within_bounds() -> None:
    # A dim filament in heavy noise (peak SNR about 8): the limits still hold.
    look = synth.Look(contrast=0.12, read_noise=0.015, full_well=500, debris=0)
    grey, _ = to_grey(synth.render(SHAPE, [SINE], look, 0.5, 7), "x")
    line = find_filaments(grey).filaments[0].centreline_px
    assert shape_distance(line, SINE, 1.0).mean_um < 0.5
    assert end_errors(line, SINE) < 2.0


def test_scale_bar_text_and_debris_never_become_robots() -> None:
    look = synth.Look(debris=12, scale_bar_um=60)  # a 120 px bar, longer than any length rule
    grey, _ = to_grey(synth.render(SHAPE, [], look, 0.5, 3), "x")
    result = find_filaments(grey)
    assert result.filaments == []
    # the bar is recognised as one (120 px long), its "60 um" as its label, not as candidates
    assert [round(b.length_px) for b in result.bars] == [120] and result.bars[0].labels
    assert "shorter than" in " | ".join(c.reason for c in result.rejected)  # the specks


def test_round_or_fat_blobs_fail_the_aspect_rule() -> None:
    # Out-of-focus debris smeared along a line: 70 px long but about 20 px wide.
    line = np.array([[120.0, 128.0], [190.0, 128.0]])
    fat = synth.Look(width_px=22.0, psf_sigma_px=3.0, debris=0, scale_bar_um=0)
    grey, _ = to_grey(synth.render(SHAPE, [line], fat, 0.5, 4), "x")
    result = find_filaments(grey)
    assert result.filaments == []
    assert any("aspect ratio" in c.reason for c in result.rejected)


def test_length_rule_at_its_edge() -> None:
    line = np.array([[100.0, 128.0], [160.0, 128.0]])  # 60 px
    grey, _ = to_grey(synth.render(SHAPE, [line], synth.Look(debris=0, scale_bar_um=0), 0.5, 4), "x")
    assert len(find_filaments(grey, min_length_px=56).filaments) == 1
    assert find_filaments(grey, min_length_px=64).filaments == []


def write(tmp: Path, name: str, lines: list[np.ndarray], **kw: object) -> Path:
    look = synth.Look(**{"debris": 6, **kw})  # type: ignore[arg-type]
    img = synth.render(SHAPE, lines, look, 0.25, 5)
    path = tmp / name
    if name.endswith(".tif"):
        synth.write_tiff(path, img, 0.25, "imagej")
    else:
        synth.write_png(path, img)
    return path


def test_cli_uses_tiff_scale_and_records_the_image(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    img = write(tmp_path, "fil.tif", [ARC], bits=16)
    out = tmp_path / "sub" / "scene.json"
    out.parent.mkdir()
    assert main.main(["trace", str(img), "--out", str(out), "--origin-um", "10,20"]) == 0
    scene = load_scene(out)
    assert scene.image == {
        "path": "../fil.tif",
        "um_per_px": 0.25,
        "origin_um": [10.0, 20.0],
        "size_px": [320, 256],
    }
    poly = np.asarray(scene.robots[0].polyline_um)
    # back to px with the documented map: x = 10 + 0.25 col, y = 20 + 0.25 (255 - row)
    px = np.column_stack(((poly[:, 0] - 10) / 0.25, 255 - (poly[:, 1] - 20) / 0.25))
    assert shape_distance(px, ARC, 1.0).mean_um < 0.5
    assert "ImageJ tags" in capsys.readouterr().out


def test_two_filaments_named_by_position_and_pick(tmp_path: Path) -> None:
    # The letter K: an upright stroke and a chevron to its right.
    stem = np.array([[60.0, 40.0], [60.0, 220.0]])
    chevron = np.array([[200.0, 40.0], [90.0, 130.0], [200.0, 220.0]])
    img = write(tmp_path, "k.png", [stem, chevron])
    out = tmp_path / "k.json"
    assert main.main(["trace", str(img), "--out", str(out), "--um-per-px", "0.5"]) == 0
    names = [r.name for r in load_scene(out).robots]
    assert names == ["left", "right"]
    assert main.main(["trace", str(img), "--out", str(out), "--um-per-px", "0.5", "--pick", "2"]) == 0
    robots = load_scene(out).robots
    assert len(robots) == 1 and max(p[0] for p in robots[0].polyline_um) > 0.5 * 190


def test_frame_of_a_video(tmp_path: Path) -> None:
    frames = [
        synth.render(SHAPE, [ARC + np.array([dx, 0.0])], synth.Look(), 0.5, k) for k, dx in enumerate((0, 20))
    ]
    synth.write_tiff_stack(tmp_path / "v.tif", np.stack(frames), 0.5, fps=10)
    out = tmp_path / "f.json"
    assert main.main(["trace", str(tmp_path / "v.tif"), "--out", str(out), "--frame", "1"]) == 0
    x = np.asarray(load_scene(out).robots[0].polyline_um)[:, 0] / 0.5
    assert x.mean() == pytest.approx(ARC[:, 0].mean() + 20, abs=1.0)


def bad(tmp_path: Path, capsys: pytest.CaptureFixture[str], *argv: str) -> str:
    out = tmp_path / "never.json"
    assert main.main(["trace", *argv, "--out", str(out)]) == 2
    assert not out.exists()
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "\n" not in err
    return err


def test_bad_inputs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    blank = tmp_path / "blank.png"
    synth.write_png(blank, np.full(SHAPE, 40, dtype=np.uint8))
    noise = tmp_path / "noise.png"
    synth.write_png(noise, synth.render(SHAPE, [], synth.Look(debris=0, scale_bar_um=0), 0.5, 1))
    assert "no filament found" in bad(tmp_path, capsys, str(blank), "--um-per-px", "1")
    assert "no filament found" in bad(tmp_path, capsys, str(noise), "--um-per-px", "1")
    two = write(tmp_path, "two.png", [ARC, np.array([[20.0, 20.0], [120.0, 40.0]])])
    msg = bad(tmp_path, capsys, str(two), "--um-per-px", "0.5", "--one")
    assert "2 filaments where one is needed: 1: length" in msg and "at (" in msg and "--pick" in msg
    assert "--pick: expected 1..2" in bad(tmp_path, capsys, str(two), "--um-per-px", "0.5", "--pick", "3")
    assert "no scale" in bad(tmp_path, capsys, str(two))
    assert "--um-per-px" in bad(tmp_path, capsys, str(two), "--um-per-px", "-1")
    cut = tmp_path / "cut.png"
    cut.write_bytes(two.read_bytes()[:300])
    assert str(cut) in bad(tmp_path, capsys, str(cut), "--um-per-px", "1")
    empty = tmp_path / "empty.tif"
    empty.write_bytes(b"")
    assert "empty file" in bad(tmp_path, capsys, str(empty), "--um-per-px", "1")
    assert "file not found" in bad(tmp_path, capsys, str(tmp_path / "nope.png"), "--um-per-px", "1")


def test_written_scene_is_json_with_the_image_field(tmp_path: Path) -> None:
    img = write(tmp_path, "s.png", [SINE])
    out = tmp_path / "s.json"
    assert main.main(["trace", str(img), "--out", str(out), "--um-per-px", "0.5"]) == 0
    data = json.loads(out.read_text())
    assert data["image"]["path"] == "s.png" and data["image"]["um_per_px"] == 0.5


