"""The compare video's HUD (issue 22): distances in µm, a legend with the prediction, in one place,
never over the burned-in scale bar or the robot."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import main
from observe import synth
from observe.pixels import PixelMap
from sim_core.files.scene import load_scene, save_scene, scene_from_dict
from sim_core.model.runner import run_scene
from tests.builders import scene_dict

S = 0.5
SHAPE = (240, 320)  # rows, cols: zoom 2 (640 // 320), a 640 x 480 surface
FPS = 10.0


def overlaps(box: list[int] | tuple[int, ...], x: np.ndarray, y: np.ndarray) -> int:
    return int(((x >= box[0]) & (x < box[2]) & (y >= box[1]) & (y < box[3])).sum())


def boxes_meet(a: list[int] | tuple[int, ...], b: list[int] | tuple[int, ...]) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def test_layout_by_hand() -> None:
    from headless.cli.headless_env import init_headless_display

    init_headless_display()
    from headless.reports.compare_video import hud_layout, legend_box_size

    lw, lh = legend_box_size()
    # Robot points in the top-right corner, the scale bar in the bottom-right: the legend goes
    # to the bottom left (the first corner of tr, br, bl, tl that is clear), the title top left.
    robot = np.array([[600.0, 20.0], [560.0, 40.0]])
    bar = (500, 420, 630, 470)
    layout = hud_layout((640, 480), [bar], robot, "t = 1.00 s")
    assert layout.legend == (8, 480 - lh - 8, 8 + lw, 480 - 8)
    assert layout.title[:2] == (8, 8)
    # Nothing in the way: the legend top right.
    assert hud_layout((640, 480), [], robot[:0], "t").legend[:2] == (640 - lw - 8, 8)
    # A robot all along the top: the title moves down, clear of it.
    top = np.column_stack((np.linspace(0, 640, 50), np.full(50, 15.0)))
    low = hud_layout((640, 480), [bar], top, "t = 1.00 s")
    assert overlaps(low.title, top[:, 0], top[:, 1]) == 0 and overlaps(low.legend, top[:, 0], top[:, 1]) == 0
    assert not boxes_meet(low.legend, bar) and not boxes_meet(low.title, bar)


def test_burned_in_bar_is_found() -> None:
    from headless.reports.compare_video import burned_in_boxes

    look = synth.Look(scale_bar_um=40, bar_corner="br")
    img = synth.render(SHAPE, [np.array([[40.0, 120.0], [200.0, 120.0]])], look, S, 0)
    top, left, bottom, right = synth.bar_box(SHAPE, S, look)  # type: ignore[misc]
    found = burned_in_boxes(img.astype(np.float32) / 255, 2)
    assert len(found) == 1
    x0, y0, x1, y1 = found[0]
    # The found box holds the bar and its label (the true box, x 2 for the zoom) ...
    assert x0 <= 2 * left and y0 <= 2 * (bottom - 8 - 10) and x1 >= 2 * right and y1 >= 2 * (bottom - 1)
    # ... and not much more (the 4 px that join letters to the bar).
    assert x1 - x0 <= 2 * (right - left + 10) and y1 - y0 <= 2 * (bottom - top + 10)


@pytest.mark.slow  # a whole compare run
def test_hud_of_a_compare_run_keeps_clear_and_still(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # A robot along the top right whose end is pushed down, the scale bar bottom right: the legend's
    # usual corner (top right) holds the robot, its next (bottom right) the bar.
    data = scene_dict(
        [{"name": "robot", "polyline_um": [[70, 110], [150, 110]]}],
        [{"stress": [{"index": 16, "path_um": [[150, 95]]}]}],
        name="push",
        image={"path": "v.tif", "um_per_px": S, "origin_um": [0, 0], "size_px": [SHAPE[1], SHAPE[0]]},
    )
    scene = tmp_path / "scene.json"
    save_scene(scene_from_dict(data, str(scene)), scene)
    result = run_scene(load_scene(scene), keep_frames=True)
    states = [result.initial, *result.pushes[0].frames]  # type: ignore[misc]
    dt = load_scene(scene).params.dt_s
    m = PixelMap(S, SHAPE[0])
    n = 12
    lines = [m.to_px(states[min(len(states) - 1, int(k / FPS / dt + 1e-9))]) for k in range(n)]
    look = synth.Look(debris=3, scale_bar_um=40, bar_corner="br")
    video = tmp_path / "v.tif"
    synth.write_tiff_stack(
        video, np.stack(synth.render_video(SHAPE, [[ln] for ln in lines], look, S)), S, FPS
    )
    import headless.reports.compare_video as cv

    seen: list[tuple[str, Any]] = []
    real = cv.draw_overlay

    def spy(*args: Any) -> None:
        seen.append((args[7], args[8]))
        real(*args)

    monkeypatch.setattr(cv, "draw_overlay", spy)
    out = tmp_path / "out"
    assert main.main(["compare", str(video), "--scene", str(scene), "--out", str(out)]) == 0
    summary = json.loads((out / "compare.json").read_text())
    legend, title, zoom = summary["legend_box_px"], summary["title_box_px"], summary["hud_zoom"]
    assert zoom == 2
    # Every pixel the robot takes in any frame (its analytic centreline, 3 px either side for
    # its width and blur), on the 2x surface; and the burned-in bar's box.
    pts = np.vstack([synth.dense(ln, 0.5) for ln in lines])
    ring = np.array([[dx, dy] for dx in (-3, 0, 3) for dy in (-3, 0, 3)], dtype=float)
    robot = ((pts[:, None, :] + ring[None, :, :]).reshape(-1, 2) + 0.5) * zoom
    top, left, bottom, right = synth.bar_box(SHAPE, S, look)  # type: ignore[misc]
    bar = (left * zoom, top * zoom, right * zoom, bottom * zoom)
    for box in (legend, title):
        assert overlaps(box, robot[:, 0], robot[:, 1]) == 0
        assert not boxes_meet(box, bar)
    # One place in every frame, and the title in µm with the Hausdorff distance.
    assert len(seen) == n and all(layout == seen[0][1] for _, layout in seen)
    assert list(seen[0][1].legend) == legend
    assert all("\u00b5m" in t and "Hausdorff" in t and " um" not in t for t, _ in seen)
    from headless.reports.compare_video import LEGEND

    assert any(text.startswith("prediction") for _, text in LEGEND)
