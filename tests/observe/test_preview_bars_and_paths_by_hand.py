"""The preview's drawing, the scale bar's edges, the longest-path fallback and the matching of
traced shapes to a scene's robots, on hand-built inputs whose answers are worked out here.

Written against the surviving mutants of ``bench/mutation.py``'s observe group (docs/testing.md).
"""

from __future__ import annotations

import numpy as np
import pytest

from observe import preview, synth
from observe.pixels import PixelMap
from observe.scale_bar import ScaleBar, find_scale_bars, um_per_px_from_bar
from observe.shapes import observed_shapes
from observe.skeleton_graph import longest_path
from observe.trace import Candidate, TraceResult, arc_length
from sim_core import InputError
from sim_core.model import ModelParams, RobotSpec, Scene

ROWS, COLS = 240, 320


def picture(result: TraceResult, names: list[str], um_per_px: float | None = None) -> np.ndarray:
    return preview.render_preview(np.zeros((ROWS, COLS)), result, names, um_per_px)


def where(pic: np.ndarray, colour: tuple[int, int, int]) -> tuple[np.ndarray, np.ndarray]:
    """(rows, cols) of the pixels drawn exactly in ``colour``."""
    return np.nonzero((pic == colour).all(axis=2))


def inked(pic: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(rows, cols) of every pixel drawn on the black ground (text is anti-aliased)."""
    return np.nonzero(pic.max(axis=2) > 40)


# ------------------------------------------------------------------ the preview
def test_rejected_path_drawn_and_its_verdict_centred_on_it() -> None:
    path = np.column_stack((np.arange(20.0, 120.0), np.full(100, 30.0)))  # along row 30
    c = Candidate(path, 100.0, 1.0, (200.0, 150.0), 100, "shorter than 140 px")
    pic = picture(TraceResult([], [c]), [])
    rows, cols = where(pic, preview.REJECTED)
    assert set(cols[rows == 30]) >= set(range(20, 120))  # the whole path, one px wide
    rows, cols = inked(pic)
    on_path = rows == 30
    text_r, text_c = rows[~on_path], cols[~on_path]
    assert len(text_c) > 20  # "too short" written ...
    assert text_c.min() < 200 < text_c.max() and text_r.min() < 150 < text_r.max()  # ... centred
    assert (
        abs((text_c.min() + text_c.max()) / 2 - 200) <= 3
        and abs((text_r.min() + text_r.max()) / 2 - 150) <= 3
    )


def test_robot_label_above_right_of_its_middle_point() -> None:
    line = np.column_stack((np.full(181, 60.0), np.arange(30.0, 211.0)))  # down column 60
    c = Candidate(line, 180.0, 3.0, (60.0, 120.0), 540, centreline_px=line)
    pic = picture(TraceResult([c]), ["robot"], 0.5)
    rows, cols = where(pic, preview.ROBOT)
    assert set(rows[cols <= 61]) >= set(range(31, 210))  # the centreline, 2 px wide
    rows, cols = inked(pic)
    text = cols >= 63
    # the label "robot: 90 um" starts 6 px right of the middle point (60, 120) and sits on the
    # baseline 6 px above it: its glyphs within a font height (10 px) above row 114, and none
    # reaching the point a third of the way down (row 90)
    assert 64 <= cols[text].min() <= 68
    assert rows[text].min() >= 103 and rows[text].max() <= 117


def test_bar_box_and_label_boxes_drawn_around_them() -> None:
    bar = ScaleBar(100.0, 3, (200, 180, 203, 280), labels=[(185, 210, 196, 250)])
    pic = picture(TraceResult([], bars=[bar]), [])
    rows, cols = where(pic, preview.BAR)
    # the box (top, left, bottom, right) = (200, 180, 203, 280) drawn 2 px outside on each side
    assert {198, 204} <= set(rows[(cols > 182) & (cols < 276)])
    assert {178, 281} <= set(cols[(rows > 199) & (rows < 203)])
    lrows, lcols = where(pic, preview.LABEL)
    assert lrows.min() == 184 and lcols.min() == 209 and lrows.max() == 196 and lcols.max() == 250


# ------------------------------------------------------------------ the scale bar
def test_a_two_row_bar_is_a_bar_and_one_row_is_not() -> None:
    rng = np.random.default_rng(3)
    for thick, found in ((2, True), (1, False)):
        z = rng.standard_normal((ROWS, COLS))  # already flat: one unit is one noise sigma
        z[200 : 200 + thick, 220:300] = 80.0  # 80 px long, square ends
        bars = find_scale_bars(z, z, 1)
        assert (len(bars) == 1) is found
        if found:
            assert bars[0].thickness_px == 2 and abs(bars[0].length_px - 80.0) <= 1.0
            # its box (top, left, bottom, right; bottom and right exclusive) is the bar's pixels
            assert bars[0].box == (200, 220, 202, 300) and not bars[0].vertical


def test_scale_bar_um_agrees_within_half_a_percent() -> None:
    bars = [ScaleBar(60.0, 3, (0, 0, 3, 60)), ScaleBar(100.0, 3, (10, 0, 13, 100))]
    s, source = um_per_px_from_bar(bars, 50.0, None, "m.png")
    assert s == 0.5 and source == "the 100.0 px scale bar of 50 um"  # the longest bar
    assert um_per_px_from_bar(bars, 50.0, 0.5024, "m.png")[0] == 0.5  # 0.48 % off: agreed
    assert um_per_px_from_bar(bars, 50.0, 0.4976, "m.png")[0] == 0.5
    for off in (0.5026, 0.4974):
        with pytest.raises(InputError) as err:
            um_per_px_from_bar(bars, 50.0, off, "m.png")
        assert str(err.value) == (
            f"m.png: --scale-bar-um: the 100.0 px scale bar gives 0.5 um/px, --um-per-px says {off:g}: "
            "give one of them"
        )
    with pytest.raises(InputError) as err:
        um_per_px_from_bar([], 50.0, None, "m.png")
    assert (
        str(err.value) == "m.png: --scale-bar-um: no scale bar found in the image; give --um-per-px instead"
    )


# ------------------------------------------------------------------ the longest path
def test_longest_path_of_an_l_and_an_antidiagonal() -> None:
    skel = np.zeros((12, 12), bool)
    skel[2, 1:9] = True  # row 2, columns 1..8
    skel[2:8, 8] = True  # then down column 8 to row 7
    path = longest_path(skel)
    assert {tuple(path[0]), tuple(path[-1])} == {(2, 1), (7, 8)}
    # along the row to (2, 7), one diagonal step past the corner to (3, 8), down: 10 + sqrt 2
    assert len(path) == 12 and len({tuple(p) for p in path}) == 12
    assert arc_length(path.astype(float)) == pytest.approx(10 + np.sqrt(2))
    anti = np.zeros((12, 12), bool)
    for r in range(7):
        anti[r + 2, 9 - r] = True  # up-right to down-left
    path = longest_path(anti)
    assert {tuple(path[0]), tuple(path[-1])} == {(2, 9), (8, 3)}
    assert arc_length(path.astype(float)) == pytest.approx(6 * np.sqrt(2))
    one = np.zeros((5, 5), bool)
    one[2, 3] = True
    assert longest_path(one).tolist() == [[2, 3]]


# ------------------------------------------------------------------ shapes for a scene's robots
def two_filaments() -> tuple[np.ndarray, PixelMap]:
    m = PixelMap(0.5, ROWS)
    lower = m.to_px(np.array([[20.0, 30.0], [140.0, 30.0]]))  # 120 um at y = 30 um
    upper = m.to_px(np.array([[20.0, 90.0], [100.0, 90.0]]))  # 80 um at y = 90 um
    img = synth.render((ROWS, COLS), [lower, upper], synth.Look(debris=0, scale_bar_um=0), 0.5, 1)
    return img.astype(float) / 255.0, m


def test_each_robot_gets_the_filament_nearest_it() -> None:
    grey, m = two_filaments()
    robots = (
        RobotSpec("top", ((25.0, 88.0), (95.0, 88.0))),
        RobotSpec("bottom", ((30.0, 33.0), (130.0, 33.0))),
    )
    got = observed_shapes(grey, Scene(ModelParams(), robots), m, "f.png")
    assert list(got) == ["top", "bottom"]
    assert abs(got["top"][:, 1].mean() - 90.0) < 0.5 and abs(got["bottom"][:, 1].mean() - 30.0) < 0.5
    assert abs(arc_length(got["top"]) - 80.0) < 2.5 and abs(arc_length(got["bottom"]) - 120.0) < 2.5


def test_a_count_mismatch_lists_the_filaments() -> None:
    grey, m = two_filaments()
    three = tuple(RobotSpec(n, ((0.0, y), (50.0, y))) for n, y in (("a", 10.0), ("b", 50.0), ("c", 90.0)))
    with pytest.raises(InputError) as err:
        observed_shapes(grey, Scene(ModelParams(), three), m, "f.png frame 3")
    text = str(err.value)
    assert text.startswith("f.png frame 3: 2 filaments where 3 are needed (the scene's robots): 1: length")
    assert text.count(" um) at (") == 2
    with pytest.raises(InputError, match="2 filaments where 1 is needed"):
        observed_shapes(grey, Scene(ModelParams(), three[:1]), m, "f.png")


def test_a_bar_is_at_most_a_quarter_as_thick_as_long_with_two_px_of_slack() -> None:
    # the rule: 4 x thickness <= length + 8 (2 px of slack on each of its 4 sides, f = 1):
    # 38 px long, 11 rows (44 <= 46) is a bar; 12 rows (48 > 46) is too thick to be one
    rng = np.random.default_rng(5)
    for thick, found in ((11, True), (12, False)):
        z = rng.standard_normal((ROWS, COLS))
        z[100 : 100 + thick, 150:188] = 80.0
        bars = find_scale_bars(z, z, 1)
        assert (len(bars) == 1) is found
        if found:
            assert bars[0].thickness_px == thick and abs(bars[0].length_px - 38.0) <= 1.0


def test_graph_of_a_line_a_t_and_a_ring_by_hand() -> None:
    from observe.skeleton_graph import build_graph

    line = np.zeros((10, 12), bool)
    line[4, 2:10] = True  # 8 pixels: two ends, one branch 7 px long
    g = build_graph(line)
    assert g.node_kind == ["end", "end"] and len(g.branches) == 1
    assert g.branches[0].length == pytest.approx(7.0)
    tee = line.copy()
    tee[5:9, 6] = True  # a stem down from (4, 6) to (8, 6)
    g = build_graph(tee)
    # (4, 5), (4, 6), (4, 7) and (5, 6) touch each other and have 3 or 4 neighbours: one junction
    # node; its arms run from (4, 5) to the end (4, 2), 3 px, from (4, 7) to (4, 9), 2 px, and
    # from (5, 6) to (8, 6), 3 px
    assert sorted(g.node_kind) == ["end", "end", "end", "junction"] and len(g.branches) == 3
    junction = g.node_kind.index("junction")
    assert sorted(map(tuple, g.node_pixels[junction])) == [(4, 5), (4, 6), (4, 7), (5, 6)]
    assert sorted(round(b.length, 6) for b in g.branches) == [2.0, 3.0, 3.0]
    ring = np.zeros((10, 10), bool)
    # a square of side 4 px without its corner pixels (with them, each corner's neighbours
    # would have 3 neighbours): every pixel has 2, a closed branch and no node
    ring[2, 3:6] = ring[6, 3:6] = ring[3:6, 2] = ring[3:6, 6] = True
    g = build_graph(ring)
    assert g.node_kind == [] and len(g.branches) == 1 and g.branches[0].closed


WEB = """
..#..........#..........##....##
.#............#........#.....#..
.#.............#......#......#..
.#..............#....#......#...
.#...............####.......#...
#...............#....#######....
#..............#................
#.............#.................
#..........###..................
#........##.....................
#.......#.......................
.#.....#........................
.#...##.........................
..###...........................
...#............................
..#.............................
"""

CHAIN = """
..................##.........
....................#........
.....................######..
......................#....#.
..........#...........#....#.
..........#...........#.....#
..........#...........#.....#
...........#..........#.....#
...........##.........#....#.
...........#.###########..#..
..........#.............##...
.........#...................
.........#...................
.........#...................
.........#...................
........#....................
.....###.....................
....#........................
....#........................
....#........................
...#.........................
...#.........................
...#.........................
#..#.........................
.##..........................
...#.........................
...#.........................
...#.........................
....#........................
.....########................
......#......#...............
......#.......#...#..........
......#........###...........
.....#.......................
"""


@pytest.mark.parametrize("art", [WEB, CHAIN], ids=["web", "chain"])
def test_every_branch_of_a_web_joins_two_nodes(art: str) -> None:
    # skeletons of thresholded random blobs (found by a seeded search for graphs whose branches
    # are walked from several junctions in turn, and whose junction pixels touch other nodes):
    # every pixel lies on a node or a branch, and every branch runs between two nodes; none may
    # be left over as a ring, which would lose the branch it belongs to
    from observe.skeleton_graph import build_graph

    skel = np.array([[ch == "#" for ch in row] for row in art.strip().splitlines()])
    g = build_graph(skel)
    assert g.node_kind.count("junction") >= 2
    covered = {tuple(p) for b in g.branches for p in b.pixels} | {tuple(p) for n in g.node_pixels for p in n}
    assert covered == {tuple(p) for p in np.argwhere(skel)}
    assert all(not b.closed and b.start >= 0 and b.stop >= 0 for b in g.branches)
    # and a branch stops at the first node it meets: no node pixel inside a branch
    nodes = {tuple(p) for n in g.node_pixels for p in n}
    assert all(not ({tuple(p) for p in b.pixels[1:-1]} & nodes) for b in g.branches)
