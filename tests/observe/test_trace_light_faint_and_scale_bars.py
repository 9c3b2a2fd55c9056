"""``trace`` under uneven light, at low contrast, with scale bars and labels, and its preview.

Each case: the right number of robots (no scale bar, no artefact), each within 0.5 px mean
and 2 % length of its analytic truth (1 px and 5 % at contrast-to-noise 2), and the scale bar
found with its length within 1 px. Images from ``observe/synth.py`` and from a second
generator with another drawing and noise model (``foreign_micrographs.py``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import main
from observe import synth
from observe.images import to_grey
from observe.trace import arc_length, find_filaments
from sim_core.files.scene import load_scene
from sim_core.studies.metrics import shape_distance
from tests.observe import foreign_micrographs as foreign

SHAPE = (256, 320)
ARC = synth.arc((160.0, 200.0), 120.0, 30.0, 150.0)
SINE = synth.sine((30.3, 128.6), 260.0, 30.0, 1.0)
TALL_SINE = synth.sine((40.0, 120.0), 560.0, 25.0, 1.5)[:, ::-1]  # (col, row) swapped: upright


def one_robot(img: np.ndarray, truth: np.ndarray, mean_px: float = 0.5, length: float = 0.02) -> None:
    result = find_filaments(to_grey(img, "x")[0])
    assert len(result.filaments) == 1, [c.reason for c in result.rejected]
    line = result.filaments[0].centreline_px
    assert shape_distance(line, truth, 1.0).mean_um < mean_px  # px: the lines are in px
    assert abs(arc_length(line) / arc_length(truth) - 1) < length


@pytest.mark.parametrize(("cnr", "mean_px", "length"), [(2.0, 1.0, 0.05), (3.0, 0.5, 0.02), (6.0, 0.5, 0.02)])
@pytest.mark.parametrize("truth", [ARC, SINE], ids=["arc", "sine"])
def test_faint_filament_found_whole(cnr: float, mean_px: float, length: float, truth: np.ndarray) -> None:
    for seed in (1, 2):
        one_robot(synth.render(SHAPE, [truth], synth.faint(cnr), 0.5, seed), truth, mean_px, length)


@pytest.mark.parametrize(
    "look",
    [
        synth.Look(vignette=0.7, illumination=0.0, scale_bar_um=40),  # corners at 0.3 of the centre
        synth.Look(vignette=0.7, illumination=0.0, scale_bar_um=40, bright=False),
        synth.Look(ramp=1.2, illumination=0.0, scale_bar_um=40),  # 0.4 to 1.6 left to right
        synth.Look(ramp=1.2, vignette=0.5, scale_bar_um=40, bright=False, bits=16),
    ],
    ids=["vignette", "vignette-dark", "ramp", "ramp-vignette-dark"],
)
def test_uneven_light_makes_no_robot_and_loses_none(look: synth.Look) -> None:
    for seed in (1, 2):
        one_robot(synth.render(SHAPE, [SINE], look, 0.5, seed), SINE)


def test_tall_dark_image_with_vignette_has_no_corner_robots() -> None:
    look = synth.Look(background=0.03, contrast=0.3, vignette=0.7, scale_bar_um=40, bits=16)
    for seed in (1, 2, 3):
        one_robot(synth.render((640, 240), [TALL_SINE], look, 0.5, seed), TALL_SINE)
        empty = find_filaments(to_grey(synth.render((640, 240), [], look, 0.5, seed), "x")[0])
        assert empty.filaments == [], [c.reason for c in empty.rejected]


@pytest.mark.parametrize("seed", range(6))
def test_noise_alone_is_never_a_robot(seed: int) -> None:
    # the ridge hysteresis must not string noise into a filament: flat, vignetted, 8- and 16-bit
    look = synth.faint(2.0, vignette=0.6 * (seed % 2), bits=8 if seed < 3 else 16)
    result = find_filaments(to_grey(synth.render(SHAPE, [], look, 0.5, seed), "x")[0])
    assert result.filaments == []


@pytest.mark.parametrize("halo", [0.5, 1.0, 2.0])
def test_phase_halo_does_not_split_a_dark_filament(halo: float) -> None:
    look = synth.Look(bright=False, halo=halo, debris=4, scale_bar_um=40)
    for truth in (ARC, SINE):
        one_robot(synth.render(SHAPE, [truth], look, 0.5, 3), truth)


BAR_LOOKS = {
    "white": synth.Look(scale_bar_um=50),
    "grey-noisy": synth.Look(scale_bar_um=50, bar_level=0.6, bar_before_noise=True),
    "black-on-bright": synth.Look(scale_bar_um=50, bright=False),
    "light-on-dark-filament": synth.Look(scale_bar_um=50, bright=False, bar_level=0.95),
    "dim-noisy-16-bit": synth.Look(scale_bar_um=50, bar_level=0.35, bar_before_noise=True, bits=16),
    "no-label-top-left": synth.Look(scale_bar_um=50, bar_label=False, bar_corner="tl"),
}


@pytest.mark.parametrize("name", list(BAR_LOOKS))
def test_scale_bar_found_never_a_robot(name: str) -> None:
    look = BAR_LOOKS[name]
    img = synth.render(SHAPE, [ARC], look, 0.5, 4)
    result = find_filaments(to_grey(img, "x")[0])
    assert len(result.filaments) == 1
    assert [abs(b.length_px - 100) < 1.0 for b in result.bars] == [True]  # 50 um at 0.5 um/px
    assert bool(result.bars[0].labels) == look.bar_label
    assert shape_distance(result.filaments[0].centreline_px, ARC, 1.0).mean_um < 0.5


@pytest.mark.parametrize("quality", [90, 75, 50])
def test_scale_bar_after_jpeg(quality: int) -> None:
    img = synth.jpeg_round_trip(synth.render(SHAPE, [ARC], synth.Look(scale_bar_um=60), 0.5, 5), quality)
    result = find_filaments(to_grey(img, "x")[0])
    assert len(result.filaments) == 1
    assert [round(b.length_px) for b in result.bars] == [120] and abs(result.bars[0].length_px - 120) < 1
    assert shape_distance(result.filaments[0].centreline_px, ARC, 1.0).mean_um < 0.5


def test_straight_filament_along_a_pixel_axis_near_a_corner_is_not_a_bar() -> None:
    # the edge of the bar rule: as long, as straight and as near the corner, but blurred
    line = np.array([[200.0, 235.0], [300.0, 235.0]])
    img = synth.render(SHAPE, [line], synth.Look(scale_bar_um=0, width_px=4.0), 0.5, 6)
    result = find_filaments(to_grey(img, "x")[0])
    assert result.bars == [] and len(result.filaments) == 1


@pytest.mark.parametrize("bright", [True, False])
@pytest.mark.parametrize("name", ["arc", "wave"])
def test_another_generator(bright: bool, name: str) -> None:
    # round-capped flat-topped tubes, a lamp spot, level-dependent noise, salt and pepper, a grey
    # bar with a label in another font; the dark tube clips at black (full scale) and is kept
    arc = synth.arc((170.0, 210.0), 130.0, 35.0, 145.0)
    line = arc if name == "arc" else synth.sine((40, 110), 240, 25, 1.25)
    for seed in (1, 2):
        img = foreign.draw((240, 320), [line], seed, bright=bright, bar_px=90)
        one_robot(img, foreign.tip_truth(line, 1.8))
        result = find_filaments(to_grey(img, "x")[0])
        assert len(result.bars) == 1 and abs(result.bars[0].length_px - 90) < 1.0


def write(tmp: Path, img: np.ndarray, name: str = "bar.png") -> Path:
    path = tmp / name
    synth.write_png(path, img)
    return path


def test_scale_bar_um_gives_um_per_px(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # a 50 um bar at 0.4 um/px is 125 px: 50 / 125 = 0.4 um/px, within 0.5 %
    img = write(tmp_path, synth.render(SHAPE, [ARC], synth.Look(scale_bar_um=50), 0.4, 2))
    out = tmp_path / "s.json"
    assert main.main(["trace", str(img), "--out", str(out), "--scale-bar-um", "50"]) == 0
    scene = load_scene(out)
    assert scene.image is not None and scene.image["um_per_px"] == pytest.approx(0.4, rel=0.005)
    assert len(scene.robots) == 1
    assert "scale bar: 125.0 px" in capsys.readouterr().out
    # --um-per-px that agrees (within 0.5 %) is fine
    agree = ["--scale-bar-um", "50", "--um-per-px", "0.401"]
    assert main.main(["trace", str(img), "--out", str(out), *agree]) == 0


def bad(tmp_path: Path, capsys: pytest.CaptureFixture[str], *argv: str) -> str:
    out = tmp_path / "never.json"
    assert main.main(["trace", *argv, "--out", str(out)]) == 2
    assert not out.exists()
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "\n" not in err
    return err


def test_scale_bar_um_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    img = write(tmp_path, synth.render(SHAPE, [ARC], synth.Look(scale_bar_um=50), 0.4, 2))
    clash = bad(tmp_path, capsys, str(img), "--scale-bar-um", "50", "--um-per-px", "0.403")
    assert "--scale-bar-um" in clash and "0.403" in clash and "125.0 px" in clash
    no_bar = write(tmp_path, synth.render(SHAPE, [ARC], synth.Look(scale_bar_um=0), 0.4, 2), "nobar.png")
    assert "no scale bar found" in bad(tmp_path, capsys, str(no_bar), "--scale-bar-um", "50")


def test_no_filament_names_the_best_contrast(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # a scale bar and debris only: exit 2, never 0 with nothing or only artefacts
    img = write(tmp_path, synth.render(SHAPE, [], synth.Look(scale_bar_um=50, debris=8), 0.4, 2))
    msg = bad(tmp_path, capsys, str(img), "--um-per-px", "0.4")
    assert "no filament found" in msg and "best candidate's contrast-to-noise is" in msg


def test_too_faint_rule_at_its_edge() -> None:
    from observe import trace

    img = to_grey(synth.render(SHAPE, [ARC], synth.faint(3.0), 0.5, 1), "x")[0]
    c = find_filaments(img).filaments[0].contrast
    try:
        trace.MIN_CONTRAST = c * 1.01  # just above the filament's own contrast: rejected as faint
        result = find_filaments(img)
        assert result.filaments == [] and "too faint" in result.rejected[0].reason
        trace.MIN_CONTRAST = c * 0.99
        assert len(find_filaments(img).filaments) == 1
    finally:
        trace.MIN_CONTRAST = 1.0


def test_preview_shows_each_verdict(tmp_path: Path) -> None:
    import imageio.v3 as iio

    from observe import preview

    img = write(tmp_path, synth.render(SHAPE, [ARC], synth.Look(scale_bar_um=50, debris=8), 0.4, 2))
    out, png = tmp_path / "s.json", tmp_path / "p.png"
    assert main.main(["trace", str(img), "--out", str(out), "--um-per-px", "0.4", "--preview", str(png)]) == 0
    pic = iio.imread(png)
    assert pic.shape == (*SHAPE, 3)
    line = np.round(load_scene(out).robots[0].polyline_um).astype(int)  # any point will do
    assert len(line) > 0
    colours = {tuple(c) for c in pic.reshape(-1, 3)}
    assert preview.ROBOT in colours and preview.BAR in colours and preview.REJECTED in colours
    # the robot's colour lies along its centreline (px = um / 0.4, rows from the bottom)
    mid = ARC[len(ARC) // 2]
    patch = pic[int(mid[1]) - 2 : int(mid[1]) + 3, int(mid[0]) - 2 : int(mid[0]) + 3]
    assert (patch == preview.ROBOT).all(axis=2).any()


def test_preview_written_when_nothing_is_found_and_refused_when_unwritable(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    img = write(tmp_path, synth.render(SHAPE, [], synth.Look(scale_bar_um=50), 0.4, 2))
    png = tmp_path / "why.png"
    assert "no filament found" in bad(tmp_path, capsys, str(img), "--um-per-px", "0.4", "--preview", str(png))
    assert png.exists()  # the picture shows why
    arc = write(tmp_path, synth.render(SHAPE, [ARC], synth.Look(scale_bar_um=50), 0.4, 2), "arc.png")
    nowhere = tmp_path / "no-such-folder" / "p.png"
    assert "--preview" in bad(tmp_path, capsys, str(arc), "--um-per-px", "0.4", "--preview", str(nowhere))
    assert not nowhere.exists()


def test_verdicts_in_words() -> None:
    from observe.preview import verdict
    from observe.trace import Candidate

    def cand(reason: str) -> Candidate:
        return Candidate(np.zeros((1, 2)), 0.0, 1.0, (0.0, 0.0), 1, reason)

    assert verdict(cand("shorter than 40 px")) == "too short"
    assert verdict(cand("too faint: contrast-to-noise 0.8 below 1")) == "too faint"
    assert verdict(cand("aspect ratio 1.2 below 5 (round: debris)")) == "artefact (round)"
    assert verdict(cand("drawn at full scale (scale bar or text)")) == "artefact (overlay)"
    assert verdict(cand("artefact: runs along the image border (uneven light)")) == "artefact (border)"


@pytest.mark.parametrize("slope", [0.0, 0.03, 0.2, 0.5])
def test_straight_lines_of_any_slope_are_robots_not_bars_and_warn_nothing(slope: float) -> None:
    # A line crossing every row of its box briefly once had no full-width bar rows: an empty
    # median and a warning (exit 3 from the command). Slanted or level, blurred: a robot.
    import warnings

    line = np.array([[30.0, 60.0], [230.0, 60.0 + 200.0 * slope]])
    img = synth.render(SHAPE, [line], synth.Look(scale_bar_um=0, debris=0), 0.5, 7)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = find_filaments(to_grey(img, "x")[0])
    assert result.bars == [] and len(result.filaments) == 1
