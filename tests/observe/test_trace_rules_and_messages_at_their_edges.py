"""The tracing rules at their exact edges and the messages that name a candidate, worked by hand.

Written against the surviving mutants of ``bench/mutation.py``'s observe group (docs/testing.md):
each test states the rule a user relies on and checks it on both sides of its edge.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from observe import trace
from observe.candidates import describe, listing, pick, robot_names
from observe.pixels import PixelMap
from observe.scale import check_um_per_px, scene_pixel_map
from observe.trace import Candidate, TraceResult
from sim_core import InputError
from sim_core.model import ModelParams, RobotSpec, Scene


def cand(
    length: float = 100.0, width: float = 3.0, at: tuple[float, float] = (50.0, 20.0), contrast: float = 8.0
) -> Candidate:
    path = np.array([[at[0] - length / 2, at[1]], [at[0] + length / 2, at[1]]])
    return Candidate(path, length, width, at, int(length * width), contrast=contrast)


def straight(n: int = 50, row: float = 40.0) -> np.ndarray:
    return np.column_stack((np.arange(n, dtype=float) + 10, np.full(n, row)))


# ------------------------------------------------------------------ the candidate rule
def test_length_rule_keeps_exactly_the_minimum() -> None:
    assert trace._rejection(cand(length=40.0), 0.0, 40.0, 5.0) == ""
    assert trace._rejection(cand(length=39.99), 0.0, 40.0, 5.0) == "shorter than 40 px"


def test_contrast_rule_keeps_exactly_one() -> None:
    assert trace._rejection(cand(contrast=1.0), 0.0, 40.0, 5.0) == ""
    reason = trace._rejection(cand(contrast=0.99), 0.0, 40.0, 5.0)
    assert reason == "too faint: contrast-to-noise 0.99 below 1"


def test_aspect_rule_keeps_exactly_five_to_one() -> None:
    assert trace._rejection(cand(length=50.0, width=10.0), 0.0, 40.0, 5.0) == ""
    reason = trace._rejection(cand(length=50.0, width=10.01), 0.0, 40.0, 5.0)
    assert reason == "aspect ratio 5 below 5 (round: debris)"


def test_overlay_rule_needs_half_saturated_and_straight() -> None:
    line = cand()
    line.path_px = straight()
    assert trace._rejection(line, 0.5, 40.0, 5.0) == "drawn at full scale (scale bar or text)"
    assert trace._rejection(line, 0.49, 40.0, 5.0) == ""  # under half at full scale: a filament
    bent = cand()
    bent.path_px = straight()
    bent.path_px[25, 1] += 3.0  # 3 px off its chord: curved enough to be a clipped filament
    assert trace._rejection(bent, 1.0, 40.0, 5.0) == ""
    bent.path_px[25, 1] -= 0.01
    assert trace._rejection(bent, 1.0, 40.0, 5.0) != ""


def test_border_rule_at_half_the_path() -> None:
    # 10 points, rows 0..9 down column 20 of a 100 x 100 image: rows 0, 1, 2 (x3) are within
    # 3 px of the top, rows 3..9 are not; then columns 0..2 of a path along row 50.
    c = cand()
    c.path_px = np.column_stack((np.full(10, 20.0), np.arange(10.0)))
    assert trace._along_border(c.path_px, (100, 100)) == pytest.approx(0.3)
    assert trace._rejection(c, 0.0, 1.0, 0.0, (100, 100)) == ""
    c.path_px = np.column_stack((np.arange(6.0), np.full(6, 50.0)))  # columns 0..5: 0, 1, 2 near
    assert trace._along_border(c.path_px, (100, 100)) == pytest.approx(0.5)
    assert trace._rejection(c, 0.0, 1.0, 0.0, (100, 100)).startswith("artefact: runs along the image border")
    # the far borders: columns and rows over 99 - 3 = 96
    far = np.array([[97.0, 50.0], [96.0, 50.0], [50.0, 97.0], [50.0, 96.0]])
    assert trace._along_border(far, (100, 100)) == pytest.approx(0.5)
    assert trace._along_border(far, (0, 0)) == 0.0 and trace._along_border(far[:0], (100, 100)) == 0.0


def test_chord_gap_by_hand() -> None:
    # a right-angled path (0,0) -> (4,4) -> (8,0): the corner is 4 px from the chord
    path = np.array([[0.0, 0.0], [4.0, 4.0], [8.0, 0.0]])
    assert trace._chord_gap(path) == pytest.approx(4.0)
    # measured from the first point to the last, not from the second
    path = np.array([[0.0, 0.0], [0.0, 3.0], [10.0, 0.0]])
    assert trace._chord_gap(path) == pytest.approx(3.0)
    # a closed path (ends together): its farthest point from the ends
    ring = np.array([[0.0, 0.0], [3.0, 4.0], [0.0, 0.0]])
    assert trace._chord_gap(ring) == pytest.approx(5.0)
    assert trace._chord_gap(path[:2]) == 0.0


def test_names_by_position_by_hand() -> None:
    assert trace.position_names(1) == ["robot"]
    assert trace.position_names(2) == ["left", "right"]
    assert trace.position_names(3) == ["left", "middle", "right"]
    assert trace.position_names(4) == ["f1", "f2", "f3", "f4"]
    assert robot_names(2) == ["left", "right"]


# ------------------------------------------------------------------ picking and its messages
def two() -> TraceResult:
    return TraceResult([cand(length=120.0, at=(60.0, 30.0)), cand(length=80.0, at=(200.0, 90.0))])


def test_one_names_the_file_and_lists_every_filament() -> None:
    m = PixelMap(0.5, 100)
    with pytest.raises(InputError) as err:
        pick(two(), "cells.png", None, True, m)
    assert err.value.where == "cells.png"
    assert str(err.value) == (
        "cells.png: 2 filaments where one is needed: 1: length 120 px (60 um) at (60, 30) px; "
        "2: length 80 px (40 um) at (200, 90) px; give --pick N"
    )


def test_pick_counts_from_one_at_both_ends() -> None:
    m = PixelMap(0.5, 100)
    result = two()
    assert pick(result, "x.png", 1, False, m) == [result.filaments[0]]
    assert pick(result, "x.png", 2, False, m) == [result.filaments[1]]
    for bad in (0, 3):
        with pytest.raises(InputError, match=r"--pick: expected 1\.\.2 .*got " + str(bad)):
            pick(result, "x.png", bad, False, m)
    assert pick(result, "x.png", None, False, m) == result.filaments  # all of them
    one = TraceResult(result.filaments[:1])
    assert pick(one, "x.png", None, True, m) == one.filaments  # --one with one is fine


def test_describe_and_listing_in_um_and_px() -> None:
    c = cand(length=231.4, at=(160.4, 119.6))
    assert describe(c) == "length 231 px at (160, 120) px"
    assert describe(c, PixelMap(0.5, 10)) == "length 231 px (115.7 um) at (160, 120) px"
    assert listing([c, c]) == "1: length 231 px at (160, 120) px; 2: length 231 px at (160, 120) px"


def test_nothing_found_names_the_best_candidates_contrast() -> None:
    faint = cand(length=120.0, contrast=0.7)
    faint.reason = "too faint: contrast-to-noise 0.7 below 1"
    short = cand(length=20.0, contrast=4.0)
    short.reason = "shorter than 40 px"
    with pytest.raises(InputError) as err:
        pick(TraceResult([], [faint, short]), "dim.tif", None, False, PixelMap(1.0, 10))
    text = str(err.value)
    assert text.startswith("dim.tif: no filament found among 2 region(s): the best candidate's contrast")
    assert "is 4 (length 20 px" in text  # the stronger one, not the longer one
    assert "largest: length 120 px at (50, 20) px: too faint" in text
    with pytest.raises(InputError, match="nothing stands out from the background"):
        pick(TraceResult([]), "blank.png", None, False, PixelMap(1.0, 10))


# ------------------------------------------------------------------ scales and pixel maps
def test_um_per_px_accepted_up_to_a_billion_and_above_zero() -> None:
    for good in (None, 1e-9, 0.5, 1e9):
        check_um_per_px(good)
    for bad in (0.0, -1.0, 1e9 * (1 + 1e-12), math.inf, math.nan):
        with pytest.raises(InputError, match=r"--um-per-px: expected a number of um per pixel > 0"):
            check_um_per_px(bad)
    with pytest.raises(InputError, match=r"^command line: --scale: expected"):
        check_um_per_px(0.0, "--scale")


def test_scene_pixel_map_takes_the_recorded_origin() -> None:
    robot = RobotSpec("r", ((0.0, 0.0), (10.0, 0.0)))
    bare = Scene(ModelParams(), robots=(robot,))
    assert scene_pixel_map(bare, 0.5, 200) == PixelMap(0.5, 200, (0.0, 0.0))
    recorded = Scene(
        ModelParams(), robots=(robot,), image={"path": "a.png", "um_per_px": 0.5, "origin_um": [12.5, -3.0]}
    )
    m = scene_pixel_map(recorded, 0.25, 80)
    assert m == PixelMap(0.25, 80, (12.5, -3.0))
    # the bottom-left pixel's centre is the origin; a pixel up is 0.25 um up
    assert np.allclose(m.to_um(np.array([[0.0, 79.0], [4.0, 78.0]])), [[12.5, -3.0], [13.5, -2.75]])


def test_pixel_map_round_trips_by_hand() -> None:
    m = PixelMap(2.0, 10, (100.0, 50.0))
    px = np.array([[0.0, 9.0], [3.0, 0.0], [1.5, 4.5]])
    um = np.array([[100.0, 50.0], [106.0, 68.0], [103.0, 59.0]])
    assert np.allclose(m.to_um(px), um)
    assert np.allclose(m.to_px(um), px)
    assert m.to_px([[100.0, 50.0]]).dtype == np.float64  # a list in, floats out


@pytest.mark.slow  # a 1,040 x 1,024 image: 1-5 s
def test_a_large_image_detected_at_half_resolution_keeps_full_resolution_positions() -> None:
    # over 1024 x 1024 px the detection runs on 2 x 2 means (trace.FULL_RES_DETECT_PX); paths,
    # centroids and lengths must come back in full-resolution pixels: a line from (100, 500) to
    # (900, 520) px, 800.2 px long, centred on (500, 510)
    from observe import synth

    truth = np.array([[100.0, 500.0], [900.0, 520.0]])
    assert trace.FULL_RES_DETECT_PX < 1040 * 1024
    img = synth.render((1040, 1024), [truth], synth.Look(debris=0, scale_bar_um=0), 0.5, 1)
    (robot,) = trace.find_filaments(img.astype(float) / 255.0).filaments
    assert np.hypot(robot.centroid_px[0] - 500.0, robot.centroid_px[1] - 510.0) < 2.0
    ends = robot.path_px[[0, -1]]
    assert np.abs(ends - truth).max() < 4.0 or np.abs(ends[::-1] - truth).max() < 4.0
    assert abs(robot.length_px - float(np.hypot(800.0, 20.0))) < 0.02 * 800
