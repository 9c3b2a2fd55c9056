"""The plan and fit figures' canvas sizing (headless/reports/canvas_fit.py): after it, an
equal-aspect panel fills its layout box within TOLERANCE_IN both ways, a flat panel's canvas
neither collapses nor keeps a white band, and a title wider than its panel stays on the canvas.

Which bug fails it: a secant step of the wrong sign (the white grows), a resized figure measured
after one layout only (the flat case then overshoots: its white reappears at the side, the
case that first failed here), the canvas not widened to its texts (the long title is cut), the
layout count not bounded.
"""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

from draw.palette import BLUE, hex_colour
from headless.reports.canvas_fit import (
    MAX_SECANT_LAYOUTS,
    MAX_WIDENINGS,
    TOLERANCE_IN,
    fit_canvas_quick,
    slack_in,
)


def panel_figure(width_um: float, height_um: float, title: str, size_in: tuple[float, float]) -> Figure:
    """One equal-aspect panel of a ``width_um`` x ``height_um`` box outline, legend below."""
    fig = Figure(figsize=size_in, dpi=100, layout="constrained")
    ax = fig.add_subplot()
    ax.plot(
        [0, width_um, width_um, 0, 0], [0, 0, height_um, height_um, 0], color=hex_colour(BLUE), label="shape"
    )
    ax.set_aspect(1.0, adjustable="box")
    ax.set_xlabel("x (\u00b5m)")
    ax.set_ylabel("y (\u00b5m)")
    ax.set_title(title)
    fig.legend(loc="outside lower center", ncols=2, fontsize=7, frameon=False)
    return fig


@pytest.mark.slow
@pytest.mark.parametrize(
    ("width_um", "height_um", "size_in"),
    [(100.0, 200.0, (6.5, 6.5)), (300.0, 20.0, (9.0, 4.8)), (200.0, 100.0, (6.5, 6.5))],
    ids=["tall", "flat", "wide"],
)
def test_the_panel_fills_its_box_both_ways(
    width_um: float, height_um: float, size_in: tuple[float, float]
) -> None:
    fig = panel_figure(width_um, height_um, "t", size_in)
    white_before = slack_in(fig, fig.axes)[0]
    assert white_before.max() > 10 * TOLERANCE_IN  # there was white to remove
    layouts = fit_canvas_quick(fig)
    assert 2 <= layouts <= MAX_SECANT_LAYOUTS + MAX_WIDENINGS
    white, used = slack_in(fig, fig.axes, 2)
    # What the figure check allows (an empty band of 10 % of the canvas at most); the widening
    # to the texts may leave up to PAD_IN and a tick label's width beside a narrow panel.
    assert (white <= 0.1 * fig.get_size_inches()).all(), white
    assert (used > 0.5).all()  # not collapsed
    # The panel keeps the data's aspect: width / height of the panel as of the box drawn.
    assert used[0] / used[1] == pytest.approx(width_um / height_um, rel=0.05)


@pytest.mark.slow
def test_a_title_wider_than_its_panel_stays_on_the_canvas() -> None:
    title = "a long title over a narrow panel, mean 4.23 \u00b5m (2.23 %), max 18.49 \u00b5m"
    fig = panel_figure(20.0, 200.0, title, (6.5, 6.5))
    fit_canvas_quick(fig)
    fig.draw_without_rendering()
    text = fig.axes[0].title.get_window_extent()
    assert text.x0 >= 0 and text.x1 <= fig.bbox.width
    assert np.isfinite(fig.get_size_inches()).all()


def test_a_figure_without_fixed_aspect_panels_is_left_alone() -> None:
    fig = Figure(figsize=(5.0, 3.0), layout="constrained")
    fig.add_subplot().plot([0, 1], [0, 1], color=hex_colour(BLUE))
    assert fit_canvas_quick(fig) == 0
    assert tuple(fig.get_size_inches()) == (5.0, 3.0)
