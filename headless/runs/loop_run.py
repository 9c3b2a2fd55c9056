"""``loop``: the plant, the observation and the input checks around :func:`sim_core.studies.run_loop`.

The closed loop itself is :mod:`sim_core.studies.closed_loop`; this module
builds what it is given: the plant (the rod reference with a shipped or given
rod, or any reading), the observation (the plant's shape as it is, or a
generated micrograph of it traced back, :mod:`observe.synth` and
:mod:`observe.shapes`), and refuses a target the robot cannot reach in length.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from sim_core import InputError
from sim_core.model import READINGS, ROD_READING, ChainState, Scene, arc_lengths
from sim_core.studies import ObserveFn, observe_exact

if TYPE_CHECKING:  # observe's modules load only when a microscope looks
    from observe.pixels import PixelMap

WHERE = "command line"
PLANTS_HELP = "rod (the rod reference, --rod NAME) or a reading"
MICROSCOPE_MARGIN = 0.5
"""Border of a micrograph around the robots and targets, as a share of the longest robot (the
planner's region is as wide, so the plant stays in view and the tracer sees a clear edge)."""


def plant_scene(scene: Scene, plant: str, rod_name: str, max_mb: float) -> Scene:
    """``scene`` under the plant: the rod reference with the rod ``rod_name``, or a reading."""
    from headless.runs.compare_run import load_rod_file

    if plant == ROD_READING:
        return scene.with_rod(load_rod_file(rod_name, max_mb))
    if plant not in READINGS:
        raise InputError(
            WHERE, "--plant", f"expected {ROD_READING} or one of {', '.join(READINGS)}, got {plant!r}"
        )
    return scene.with_params(scene.params.with_changes(reading=plant))


def check_reachable(scene: Scene, targets: Mapping[str, np.ndarray], where: str) -> None:
    """Refuse a target longer than its robot can stretch (rest length x (1 + threshold))."""
    lengths = scene.initial_state().robot_lengths_um()
    for name, target in targets.items():
        need = float(arc_lengths(np.asarray(target, dtype=np.float64))[-1])
        most = lengths[name] * (1.0 + scene.params.threshold)
        if need > most:
            raise InputError(
                where,
                name,
                f"expected a target at most {most:.1f} um long (robot {name!r} is {lengths[name]:.1f} um "
                f"and stretches by the threshold at most), got {need:.1f} um: the robot cannot reach it",
            )


@dataclass
class Microscope:
    """Micrographs of the plant's shape, traced back into shapes (what a lab would see).

    The field of view is fixed for the run (the box around the robots and targets,
    widened by :data:`MICROSCOPE_MARGIN`); frame ``k`` uses noise seed ``seed + k``.
    """

    scene: Scene
    box_um: tuple[float, float, float, float]
    um_per_px: float = 0.5
    noise: float = 0.01
    seed: int = 0
    frames: list[np.ndarray] = field(default_factory=list, repr=False)

    def pixel_map(self) -> PixelMap:
        """Pixels <-> um of every frame."""
        from observe.pixels import PixelMap

        x0, y0 = self.box_um[:2]
        return PixelMap(self.um_per_px, self.shape[0], (x0, y0))

    def extent_um(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) of a frame's pixel edges, um (for drawing it beneath)."""
        x0, y0 = self.box_um[:2]
        rows, cols = self.shape
        h = 0.5 * self.um_per_px
        return (x0 - h, y0 - h, x0 + (cols - 1) * self.um_per_px + h, y0 + (rows - 1) * self.um_per_px + h)

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols) of a frame."""
        x0, y0, x1, y1 = self.box_um
        return int(np.ceil((y1 - y0) / self.um_per_px)) + 1, int(np.ceil((x1 - x0) / self.um_per_px)) + 1

    def __call__(self, state: ChainState) -> dict[str, np.ndarray]:
        from observe.images import to_grey
        from observe.shapes import observed_shapes
        from observe.synth import Look, render

        pm = self.pixel_map()
        lines = [pm.to_px(state.points(r.name)) for r in state.robots]
        look = Look(read_noise=self.noise, full_well=0.0, debris=0, illumination=0.0, scale_bar_um=0.0)
        grey = render(self.shape, lines, look, self.um_per_px, self.seed + len(self.frames))
        self.frames.append(grey)
        where = f"micrograph {len(self.frames) - 1} of the plant"
        return observed_shapes(to_grey(grey, where)[0], self.scene, pm, where)


def microscope_for(
    scene: Scene, targets: Mapping[str, np.ndarray], um_per_px: float, noise: float, seed: int
) -> Microscope:
    """A microscope whose field of view holds the robots and the targets with a margin."""
    state = scene.initial_state()
    pts = np.concatenate([state.positions, *[np.asarray(t) for t in targets.values()]])
    pad = MICROSCOPE_MARGIN * max(state.robot_lengths_um().values())
    lo, hi = pts.min(axis=0) - pad, pts.max(axis=0) + pad
    box = (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))
    return Microscope(scene, box, um_per_px, noise, seed)


def observer(kind: str, microscope: Microscope | None) -> ObserveFn:
    """The observation named by ``--observe``: ``exact`` or ``microscope``."""
    if kind == "exact":
        return observe_exact
    assert microscope is not None
    return microscope
