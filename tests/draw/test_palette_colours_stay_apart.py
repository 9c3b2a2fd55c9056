"""The palette: role colours stay apart for colour-blind readers, and every picture uses it.

Model: Machado, Oliveira and Fernandes (2009), "A physiologically-based model
for simulation of color vision deficiency", the severity-1.0 matrices for
protanopia, deuteranopia and tritanopia, applied to linear sRGB. Distance:
CIEDE2000 between the simulated colours in CIELAB (D65); the threshold is
:data:`draw.palette.MIN_ROLE_DELTA_E` (10: clearly different at a glance; the
palette before this one measured 2.3 between threshold purple and passive blue
under deuteranopia).
"""

from __future__ import annotations

import itertools

import numpy as np
import pygame
import pytest
from matplotlib.colors import to_rgb
from skimage.color import deltaE_ciede2000, rgb2lab

from draw import palette, render
from draw.view import View
from headless.reports import figure, shape_figures
from sim_core.files.scene import load_scene
from sim_core.model.roles import ACTIVE, PASSIVE, STRESS, THRESHOLD
from sim_core.model.runner import run_scene
from tests.conftest import SCENES

MACHADO_2009 = {
    "protanopia": [[0.152286, 1.052583, -0.204868],
                   [0.114503, 0.786281, 0.099216],
                   [-0.003882, -0.048116, 1.051998]],
    "deuteranopia": [[0.367322, 0.860646, -0.227968],
                     [0.280085, 0.672501, 0.047413],
                     [-0.011820, 0.042940, 0.968881]],
    "tritanopia": [[1.255528, -0.076749, -0.178779],
                   [-0.078411, 0.930809, 0.147602],
                   [0.004733, 0.691367, 0.303900]],
}  # fmt: skip


def _linear(rgb: np.ndarray) -> np.ndarray:
    return np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)


def _gamma(lin: np.ndarray) -> np.ndarray:
    lin = np.clip(lin, 0.0, 1.0)
    return np.where(lin <= 0.0031308, 12.92 * lin, 1.055 * lin ** (1 / 2.4) - 0.055)


def simulate(rgb255: tuple[int, int, int], deficiency: str | None) -> np.ndarray:
    rgb = np.asarray(rgb255, dtype=np.float64) / 255.0
    if deficiency is None:
        return rgb
    return _gamma(np.asarray(MACHADO_2009[deficiency]) @ _linear(rgb))


def delta_e(a: np.ndarray, b: np.ndarray) -> float:
    return float(deltaE_ciede2000(rgb2lab(a[None, None, :]), rgb2lab(b[None, None, :]))[0, 0])


def test_simulation_is_the_published_model() -> None:
    # Each matrix keeps white white (rows sum to 1), and full red seen by a protanope is dark.
    for m in MACHADO_2009.values():
        assert np.allclose(np.asarray(m).sum(axis=1), 1.0, atol=1e-5)
    assert simulate((255, 0, 0), "protanopia").sum() < 1.0
    assert delta_e(simulate((40, 40, 40), None), simulate((40, 40, 40), None)) == 0.0


@pytest.mark.parametrize("deficiency", [None, "deuteranopia", "protanopia", "tritanopia"])
def test_role_colours_stay_apart(deficiency: str | None) -> None:
    roles = (STRESS, ACTIVE, THRESHOLD, PASSIVE)
    for a, b in itertools.combinations(roles, 2):
        ca, cb = (simulate(palette.ROLE_COLOURS[r], deficiency) for r in (a, b))
        assert delta_e(ca, cb) >= palette.MIN_ROLE_DELTA_E, (deficiency, a, b)


def test_the_old_palette_fails_the_same_check() -> None:
    # The check can fail: the renderer's colours before this palette (threshold purple,
    # passive blue) are 2.3 apart under deuteranopia.
    old_threshold, old_passive = (130, 60, 200), (40, 110, 200)
    d = delta_e(simulate(old_threshold, "deuteranopia"), simulate(old_passive, "deuteranopia"))
    assert d < palette.MIN_ROLE_DELTA_E


def test_roles_differ_by_marker_too() -> None:
    assert len(set(palette.ROLE_MARKERS.values())) == 4


def _rgb(colour: object) -> tuple[int, int, int]:
    return tuple(round(255 * v) for v in to_rgb(colour))  # type: ignore[arg-type, return-value]


def test_renderer_and_figures_use_the_same_colours() -> None:
    assert render.ROLE_COLOURS == palette.ROLE_COLOURS
    assert render.TARGET == palette.TARGET == _rgb(shape_figures.TARGET_STYLE["color"])
    assert render.PATH == palette.PATH == _rgb(figure.PATH_COLOUR)
    result = run_scene(load_scene(SCENES / "fig2a.json"), engine="plain")
    fig = figure.shape_figure(result)
    ax = fig.axes[0]
    drawn = {}
    for coll in ax.collections:
        label = coll.get_label()
        for role in (STRESS, ACTIVE, THRESHOLD, PASSIVE):
            if label.startswith(palette.ROLE_LABELS[role] + " (end"):
                drawn[role] = _rgb(coll.get_facecolor()[0])
    assert drawn == palette.ROLE_COLOURS  # every role of the last push, in the renderer's colour
    # ... and the renderer draws those very pixels.
    pygame.init()
    surface = pygame.Surface((400, 300))
    view = View(size_px=(400, 300))
    view.frame(result.state.positions)
    push = result.pushes[-1]
    frame = render.RenderFrame(positions=push.final, robots=result.state.robots, roles=push.roles)
    render.draw_frame(surface, view, frame, legend=False)
    pixels = {tuple(p) for p in pygame.surfarray.array3d(surface).reshape(-1, 3).tolist()}
    assert all(c in pixels for c in palette.ROLE_COLOURS.values())


def test_later_pushes_have_contrast_on_white() -> None:
    # WCAG 2 contrast ratio against white, at least 3:1 (graphics) for every push colour.
    def luminance(rgb: tuple[int, int, int]) -> float:
        r, g, b = _linear(np.asarray(rgb) / 255.0)
        return 0.2126 * r + 0.7152 * g + 0.0722 * b

    ratios = [1.05 / (luminance(c) + 0.05) for c in palette.PUSH_COLOURS]
    assert min(ratios) >= 3.0
    assert 1.05 / (luminance(palette.ORANGE) + 0.05) < 3.0  # orange would fail: it is left out
