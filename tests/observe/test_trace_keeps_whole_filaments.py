"""``trace`` keeps the whole filament: curls, letters, loops, crossings and the image border.

Every truth is analytic (:mod:`observe.synth_shapes`, or drawn here with scikit-image by another
method), and every case asserts the issue's numbers: the right number of robots, each within
0.5 px mean of its truth and within 2 % of its length.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import main
from observe import synth
from observe import synth_shapes as ss
from observe.centreline import arc_length, refine
from observe.images import to_grey
from observe.skeleton_paths import _End, pair_cost
from observe.trace import TraceResult, find_filaments
from sim_core.files.scene import load_scene
from sim_core.studies.metrics import shape_distance

SHAPE = (320, 320)
LOOK = synth.Look(debris=6, scale_bar_um=0)


def trace(lines: list[np.ndarray], seed: int = 1, shape: tuple[int, int] = SHAPE) -> TraceResult:
    grey, _ = to_grey(synth.render(shape, lines, LOOK, 0.25, seed), "x")
    return find_filaments(grey)


def assert_whole(result: TraceResult, truths: list[np.ndarray], mean_px: float = 0.5) -> None:
    """One robot per truth, each the closest to its truth, within ``mean_px`` mean and 2 % length."""
    assert len(result.filaments) == len(truths), [(c.length_px, c.reason) for c in result.filaments]
    for truth in truths:
        lines = [c.centreline_px for c in result.filaments]
        line = min(lines, key=lambda p: shape_distance(p, truth, 1.0).mean_um)
        assert shape_distance(line, truth, 1.0).mean_um < mean_px  # px here: the lines are in px
        assert arc_length(line) == pytest.approx(arc_length(truth), rel=0.02)


CURLS = {
    "P": ss.letter_p(100, 40, 240, 110),
    "U": ss.letter_u(90, 40, 230, 130),
    "J hook": ss.j_hook(200, 30, 160, 50, 220),
    "hairpin": ss.hairpin(140, 40, 220, 12),
    "arc 210": synth.arc((160, 160), 100, -15, 195),
    "arc 240": synth.arc((160, 160), 100, -30, 210),
    "arc 300": synth.arc((160, 160), 100, -60, 240),
    "arc 360": synth.arc((160, 160), 100, -90, 270),
    "spiral": ss.spiral((160, 160), 20, 25, 2.5),
    "self-crossing loop": ss.loop((40, 160), 30, 60, 1.0),
}


@pytest.mark.slow  # an image traced per case: 0.5-2 s each on the shared 2-core machine
@pytest.mark.parametrize("name", list(CURLS))
def test_a_curl_comes_out_whole_as_one_robot(name: str) -> None:
    # Before the graph, every one of these lost a part: the J a third, the 240 degree arc 23 %.
    assert_whole(trace([CURLS[name]]), [CURLS[name]])


@pytest.mark.slow  # an image traced per case: 0.5-2 s each on the shared 2-core machine
@pytest.mark.parametrize("angle", [30, 60])
def test_crossing_filaments_are_two_whole_robots(angle: int) -> None:
    lines = ss.crossing((160, 160), 260, angle)
    assert_whole(trace(lines), lines)


@pytest.mark.slow  # an image traced per case: 0.5-2 s each on the shared 2-core machine
def test_letter_k_is_two_robots_the_chevron_corner_on_the_stem() -> None:
    lines = ss.letter_k(90, 40, 240, 150)
    assert_whole(trace(lines), lines)


def test_the_p_ends_where_it_touches_its_stem() -> None:
    p = CURLS["P"]
    (fil,) = trace([p]).filaments
    assert sorted(fil.ends) == ["end", "junction"]
    line = fil.centreline_px if fil.ends[1] == "junction" else fil.centreline_px[::-1]
    assert np.hypot(*(line[-1] - p[-1])) < 3.0  # on the stem, at the touching point
    assert np.hypot(*(line[0] - p[0])) < 1.5  # the free end at the visible tip


@pytest.mark.slow  # an image traced per case: 0.5-2 s each on the shared 2-core machine
def test_a_filament_leaving_the_image_ends_on_the_border() -> None:
    full = np.array([[60.0, 160.0], [400.0, 100.0]])  # runs out through the right edge
    seen = ss.clip_to_image(full, SHAPE)
    (fil,) = trace([full]).filaments
    line = fil.centreline_px
    assert_whole(trace([full]), [seen])
    out = line[-1] if 1 in fil.border_ends else line[0]
    assert fil.border_ends in ((0,), (1,))
    assert out[0] == pytest.approx(SHAPE[1] - 1, abs=0.05)  # on the last column's centres
    assert np.all(line[:, 0] <= SHAPE[1] - 1)  # never beyond
    assert np.hypot(*(out - seen[-1])) < 1.0


@pytest.mark.slow  # an image traced per case: 0.5-2 s each on the shared 2-core machine
def test_cli_warns_and_notes_a_border_end(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    img = tmp_path / "out.png"
    synth.write_png(img, synth.render(SHAPE, [np.array([[60.0, 160.0], [400.0, 100.0]])], LOOK, 0.25, 2))
    out = tmp_path / "s.json"
    assert main.main(["trace", str(img), "--out", str(out), "--um-per-px", "0.25"]) == 0
    warns = [w for w in capsys.readouterr().err.splitlines() if w.startswith("warning:")]
    which = "last" if load_scene(out).robots[0].polyline_um[-1][0] > 75 else "first"  # 79.75 um: col 319
    assert warns == [
        f"warning: robot 'robot' leaves the image at its {which} point: its true end is not seen"
    ]
    assert "leaves the image" in load_scene(out).description


@pytest.mark.slow  # an image traced per case: 0.5-2 s each on the shared 2-core machine
def test_no_border_warning_for_a_filament_inside(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    img = tmp_path / "in.png"
    synth.write_png(img, synth.render(SHAPE, [CURLS["J hook"]], LOOK, 0.25, 2))
    assert main.main(["trace", str(img), "--out", str(tmp_path / "s.json"), "--um-per-px", "0.25"]) == 0
    assert "warning" not in capsys.readouterr().err
    assert "leaves the image" not in load_scene(tmp_path / "s.json").description


# --- cases drawn another way: round-capped strokes stamped with skimage.draw, another blur -----


def stamped(lines: list[np.ndarray], radius: float, seed: int, shape: tuple[int, int] = SHAPE) -> np.ndarray:
    """A dark filament on a bright, tilted ground: disks of ``radius`` px stamped every 0.25 px
    along each centreline on a 4x finer grid, area-averaged down, blurred (sigma 0.8 px),
    Gaussian noise; 16-bit. Its ends are round caps, a ``radius`` past the centreline's ends."""
    from scipy.ndimage import gaussian_filter
    from skimage.draw import disk

    k = 4
    fine = np.zeros((shape[0] * k, shape[1] * k), dtype=bool)
    for line in lines:
        for x, y in synth.dense(line, 0.25):
            rr, cc = disk(((y + 0.5) * k - 0.5, (x + 0.5) * k - 0.5), radius * k, shape=fine.shape)
            fine[rr, cc] = True
    cover = fine.reshape(shape[0], k, shape[1], k).mean(axis=(1, 3))
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0 : shape[0], 0 : shape[1]]
    ground = 0.7 + 0.1 * xx / shape[1] - 0.05 * yy / shape[0]
    img = ground - 0.35 * gaussian_filter(cover, 0.8) + rng.normal(0, 0.02, shape)
    return np.round(np.clip(img, 0, 1) * 65535).astype(np.uint16)


OTHER_DRAWING = {
    "J hook 250": [ss.j_hook(200, 30, 160, 45, 250)],
    "crossing 45": ss.crossing((160, 160), 240, 45),
    "P": [CURLS["P"]],
    "arc 330": [synth.arc((160, 160), 90, -75, 255)],
}


@pytest.mark.slow  # an image traced per case: 0.5-2 s each on the shared 2-core machine
@pytest.mark.parametrize("name", list(OTHER_DRAWING))
def test_round_capped_filaments_drawn_another_way_come_out_whole(name: str) -> None:
    lines = OTHER_DRAWING[name]
    grey, _ = to_grey(stamped(lines, 1.5, 3), "x")
    result = find_filaments(grey)
    assert result.polarity == "dark"
    # ends are round caps: the visible tips lie 1.5 px past each centreline end, so the truth
    # to compare with is the centreline continued 1.5 px at each free end
    truths = [_capped(line, 1.5, free_ends=name != "P") for line in lines]
    assert_whole(result, truths)


def _capped(line: np.ndarray, r: float, free_ends: bool = True) -> np.ndarray:
    a = line[0] + r * (line[0] - line[1]) / np.hypot(*(line[0] - line[1]))
    b = line[-1] + r * (line[-1] - line[-2]) / np.hypot(*(line[-1] - line[-2]))
    return np.vstack([a, line, b]) if free_ends else np.vstack([a, line])


# --- the rules, at their edges -------------------------------------------------------------


def end_at(point: tuple[float, float], heading_deg: float, curvature: float = 0.0) -> _End:
    """A branch end at (row, col) ``point`` whose path heads ``heading_deg`` into the node."""
    return _End(0, 0, np.asarray(point, dtype=np.float64), math.radians(heading_deg), curvature)


def test_straight_across_costs_nothing_and_a_turn_costs_its_angle() -> None:
    # headings are atan2(drow, dcol): 0 deg runs along +col
    a = end_at((0.0, -10.0), 0.0)  # comes in from the left, heading right
    across = end_at((0.0, 10.0), 180.0)  # leaves to the right: its heading into the node is leftwards
    up = end_at((-10.0, 0.0), 90.0)  # a branch above the node, heading down into it
    assert pair_cost(a, across) == pytest.approx(0.0, abs=1e-12)
    # to the branch above: 45 deg to the chord, 45 deg from it to the way out (up): 90 in all
    assert math.degrees(pair_cost(a, up)) == pytest.approx(90.0, abs=1e-9)


def test_curvature_predicts_the_turn_up_to_its_limit() -> None:
    # On a circle of curvature 0.02 /px a 20 px chord turns 0.2 rad from the tangent, and the
    # tangent at its far end 0.2 rad more: a path that turns so costs nothing.
    a = end_at((0.0, -10.0), 0.0, curvature=0.02)
    far = (20 * math.sin(0.2), -10.0 + 20 * math.cos(0.2))
    b = end_at(far, math.degrees(math.pi + 0.4), curvature=-0.02)  # its heading points into the node
    assert pair_cost(a, b) == pytest.approx(0.0, abs=1e-9)
    # the same path, the curvature unknown: it turns 0.2 + 0.2 rad beyond a straight line
    unknown = end_at((0.0, -10.0), 0.0), end_at(far, math.degrees(math.pi + 0.4))
    assert pair_cost(*unknown) == pytest.approx(0.4)
    # A curvature predicting more than 20 degrees counts only 20: a fork bends the skeleton.
    wild = end_at((0.0, -10.0), 0.0, curvature=1.0)
    straight = end_at((0.0, 10.0), 180.0)
    assert math.degrees(pair_cost(wild, straight)) == pytest.approx(20.0, abs=1e-9)


def _blurred(line: np.ndarray, shape: tuple[int, int] = (200, 240)) -> np.ndarray:
    return synth.filament_signal(shape, [line], synth.Look())


def test_an_end_past_the_tip_is_trimmed_back_along_the_curl() -> None:
    # A J whose path runs 6 px too far round its hook: the end comes back along the curve
    # (a half-plane test on the tangent would have cut away the hook's body instead).
    truth = ss.j_hook(120, 20, 80, 30, 230)
    longer = ss.j_hook(120, 20, 80, 30, 230 + math.degrees(6 / 30))
    line = refine(_blurred(truth), longer, 3.0).points
    assert arc_length(line) == pytest.approx(arc_length(truth), abs=0.5)
    assert np.hypot(*(line[-1] - truth[-1])) < 0.5
    assert shape_distance(line, truth, 1.0).mean_um < 0.1


def test_an_end_short_of_the_tip_is_extended_along_its_tangent() -> None:
    truth = np.array([[40.0, 100.0], [200.0, 100.0]])
    short = np.array([[40.0, 100.0], [193.0, 100.0]])
    line = refine(_blurred(truth), short, 3.0).points
    assert line[-1] == pytest.approx([200.0, 100.0], abs=0.3)


def test_a_junction_end_stays_where_it_touches() -> None:
    truth = np.array([[40.0, 100.0], [200.0, 100.0]])
    short = np.array([[40.0, 100.0], [193.0, 100.0]])
    line = refine(_blurred(truth), short, 3.0, ends=("end", "junction")).points
    assert line[-1][0] == pytest.approx(193.0, abs=0.3)


@pytest.mark.parametrize("seed", [11, 12, 13])
def test_no_zig_zag_on_a_noisy_filament(seed: int) -> None:
    # Contrast-to-noise about 3.7 (contrast 0.1 of full scale; read noise 0.015, shot noise
    # 0.022 at a 0.2 ground): a straight filament allows no turning between neighbouring 1 px
    # points; noise leaves under 0.12 rad (7 deg; measured 0.05-0.10; 0.17-0.42 before the
    # smoothing) and the length within 2 %.
    line = np.array([[30.0, 150.0], [290.0, 170.0]])
    look = synth.Look(contrast=0.1, read_noise=0.015, full_well=400, debris=0, scale_bar_um=0)
    grey, _ = to_grey(synth.render(SHAPE, [line], look, 0.25, seed), "x")
    (fil,) = find_filaments(grey).filaments
    d = np.diff(fil.centreline_px[3:-3], axis=0)
    turn = np.abs(np.diff(np.unwrap(np.arctan2(d[:, 1], d[:, 0]))))
    assert turn.max() < 0.12
    assert arc_length(fil.centreline_px) == pytest.approx(arc_length(line), rel=0.02)
    assert shape_distance(fil.centreline_px, line, 1.0).mean_um < 0.5


def test_width_at_each_point_is_the_full_width_at_half_maximum() -> None:
    # An analytic Gaussian ridge of sigma 2 px across a tilted line: FWHM 2.3548 * 2 = 4.71 px.
    # Bilinear sampling lowers the peak between pixel centres by up to h^2 |f''| / 8 = 3 % (h = 1,
    # f'' = -1 / sigma^2), which widens the half-maximum crossings by up to 0.1 px.
    yy, xx = np.mgrid[0:200, 0:240].astype(np.float64)
    a, b, c = -30.0, 160.0, 100.0 * 160.0 - 40.0 * 30.0  # the line through (40, 100) and (200, 130)
    dist = (a * xx + b * yy - c) / math.hypot(a, b)
    ridge = np.exp(-(dist**2) / (2 * 2.0**2))
    line = np.array([[40.0, 100.0], [200.0, 130.0]])
    found = refine(ridge, line, 3.0)
    assert len(found.widths) == len(found.points)
    assert 2.3548 * 2.0 <= np.median(found.widths) <= 2.3548 * 2.0 + 0.12


def test_cubic_smoothing_is_savitzky_golay_with_interp_ends() -> None:
    from scipy.signal import savgol_filter

    from observe.centreline import cubic_smooth

    p = np.random.default_rng(0).normal(size=(40, 2)).cumsum(axis=0)
    assert np.allclose(cubic_smooth(p, 11), savgol_filter(p, 11, 3, axis=0, mode="interp"), atol=1e-12)
    cubic = np.column_stack((np.arange(30.0), 0.01 * (np.arange(30.0) - 10) ** 3))
    assert np.allclose(cubic_smooth(cubic, 11), cubic, atol=1e-9)  # a cubic is its own fit


# --- the graph and the pairing on skeletons drawn by hand ------------------------------------


def skeleton_strokes(skel: np.ndarray, width: float = 2.0) -> list:
    from observe.skeleton_graph import build_graph
    from observe.skeleton_paths import strokes

    return strokes(build_graph(skel), width, lambda px: 0)


def test_a_plus_sign_is_two_straight_strokes() -> None:
    skel = np.zeros((61, 61), dtype=bool)
    skel[30, 0:61] = True
    skel[0:61, 30] = True
    found = skeleton_strokes(skel)
    assert len(found) == 2
    for s in found:
        assert s.ends == ("end", "end")
        rows, cols = s.pixels[:, 0], s.pixels[:, 1]
        assert np.ptp(rows) < 1e-9 or np.ptp(cols) < 1e-9  # straight across, not round the corner
        assert arc_length(s.pixels) == pytest.approx(60.0, abs=1e-9)


def test_a_t_is_the_bar_whole_and_the_stem_ending_at_the_junction() -> None:
    skel = np.zeros((41, 61), dtype=bool)
    skel[5, 0:61] = True
    skel[5:41, 30] = True
    found = sorted(skeleton_strokes(skel), key=lambda s: -arc_length(s.pixels))
    bar, stem_stroke = found
    assert bar.ends == ("end", "end") and arc_length(bar.pixels) == pytest.approx(60.0, abs=1e-9)
    assert sorted(stem_stroke.ends) == ["end", "junction"]
    stem = stem_stroke.pixels
    assert (40.0, 30.0) in {tuple(stem[0]), tuple(stem[-1])}  # the stem's free end
    junction_end = stem[0] if stem_stroke.ends[0] == "junction" else stem[-1]
    assert junction_end == pytest.approx([5.0, 30.0], abs=0.5)  # the junction's centre


def test_a_ring_is_one_stroke_cut_at_its_weakest_pixel() -> None:
    from skimage.draw import circle_perimeter
    from skimage.morphology import skeletonize

    from observe.skeleton_graph import build_graph
    from observe.skeleton_paths import strokes

    skel = np.zeros((50, 50), dtype=bool)
    rr, cc = circle_perimeter(25, 25, 18)
    skel[rr, cc] = True
    skel = skeletonize(skel)
    weakest = (7, 25)  # the top of the circle

    def weakness(px: np.ndarray) -> int:
        return int(np.argmin(np.hypot(px[:, 0] - weakest[0], px[:, 1] - weakest[1])))

    (ring,) = strokes(build_graph(skel), 2.0, weakness)
    assert ring.ends == ("ring", "ring")
    assert tuple(ring.pixels[0]) == weakest
    assert len(ring.pixels) == int(skel.sum())


def test_the_border_rule_at_its_edge_3_px() -> None:
    # The last pixel centre is column 199. An end 3.2 px from it is a tip, refined to where it is;
    # a path ending 2.8 px from it leaves the image: put on column 199, reported.
    inside = np.array([[40.0, 50.0], [195.8, 50.0]])
    found = refine(_blurred(inside, (100, 200)), inside, 3.0)
    assert found.border == ()
    assert found.points[-1][0] == pytest.approx(195.8, abs=0.3)
    leaving = np.array([[40.0, 50.0], [260.0, 50.0]])
    path = np.array([[40.0, 50.0], [196.2, 50.0]])
    found = refine(_blurred(leaving, (100, 200)), path, 3.0)
    assert found.border == (1,)
    assert found.points[-1] == pytest.approx([199.0, 50.0], abs=1e-6)
