"""An image without noise (the loop's microscope at zero noise, a rendered figure) is traced:
its measured noise of zero is replaced by a floor, so a blur tail one grey step above the ground
is not a ridge of infinite strength."""

from __future__ import annotations

import numpy as np

from observe.ridge_detect import NOISE_FREE_SHARE, noise_or_floor
from observe.synth import Look, render
from observe.trace import arc_length, find_filaments


def test_a_noise_free_vertical_filament_is_one_robot_of_its_length() -> None:
    look = Look(read_noise=0.0, full_well=0.0, debris=0, illumination=0.0, scale_bar_um=0.0)
    line = np.column_stack((np.full(50, 80.0), np.linspace(80.0, 240.0, 50)))  # 160 px, vertical
    grey = render((321, 241), [line], look, 0.25, 0).astype(np.float32) / 255
    result = find_filaments(grey)
    assert len(result.filaments) == 1, [c.reason for c in result.rejected]
    centre = result.filaments[0].centreline_px
    assert abs(arc_length(centre) - 160.0) < 0.02 * 160.0
    assert np.abs(centre[:, 0] - 80.0).max() < 0.5


def test_the_floor_replaces_only_a_noise_below_its_share() -> None:
    floor = 0.2
    assert noise_or_floor(0.0, floor) == floor
    below = np.nextafter(NOISE_FREE_SHARE * floor, 0.0)
    assert noise_or_floor(below, floor) == floor
    assert noise_or_floor(NOISE_FREE_SHARE * floor, floor) == NOISE_FREE_SHARE * floor  # the edge: kept
    assert noise_or_floor(0.05, floor) == 0.05  # a faint image's small noise is its own
