"""Re-calibrate the loop's model on every observation so far (``loop --refit``).

The pushes the plant was given are replayed on the model from its initial
state and the shape after each push is fitted to what was observed after it
(:func:`sim_core.studies.fit.fit`, one observation per push, under the
model's own reading: the loop plans under that reading). The fitted alpha and
threshold replace the model's only when they explain the observations better
than the model's present values by more than :data:`ADOPT_SHARE` of the present
distance plus :data:`ADOPT_FLOOR_UM` (:func:`adopts`): a model that already
agrees with the plant keeps its parameters instead of drifting to another
value that fits equally well (under ``follow`` a range of alpha often does).

Cost: the fit's grids and profiles replay every push so far some hundreds of
times per refit. Measured (a 9-point robot, two pushes, plain engine, the
2-core machine at load 4.4 to 5.0): 1.4 to 2.1 s per refit under ``follow``,
6.0 to 9.0 s under ``net``. Units: um.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from sim_core.model.specs import PushSpec, Scene

from .fit import fit

REFIT_EVALUATIONS = 40
"""Nelder-Mead runs per refit (the fit's grids and profiles come on top)."""
ADOPT_SHARE = 0.1
"""The fit must be better than the model's present values by this share of their distance ..."""
ADOPT_FLOOR_UM = 1e-3
"""... plus this much (um): far below a microscope's resolution, far above rounding (1e-15 um)."""


def adopts(before_um: float, after_um: float) -> bool:
    """The fitted values replace the model's: ``after_um`` beats ``before_um`` by the margin."""
    return after_um < before_um - (ADOPT_SHARE * before_um + ADOPT_FLOOR_UM)


@dataclass(frozen=True)
class Refit:
    """One re-calibration: the fitted alpha and threshold, the mean distance (um) to the
    observations with the model's values before (``before_um``) and with the fitted ones
    (``after_um``), and whether the model took the fitted values (``adopted``)."""

    alpha: float
    threshold: float
    before_um: float
    after_um: float
    adopted: bool

    def record(self) -> dict[str, float | bool]:
        """The numbers as loop.json keeps them."""
        return {
            "alpha": self.alpha,
            "threshold": self.threshold,
            "before_um": self.before_um,
            "after_um": self.after_um,
            "adopted": self.adopted,
        }


def refit_model(
    model: Scene,
    pushes: Sequence[PushSpec],
    observations: Sequence[Mapping[str, np.ndarray]],
    *,
    evaluations: int = REFIT_EVALUATIONS,
    engine: str = "auto",
) -> tuple[Scene, Refit]:
    """``model`` re-calibrated on ``observations[k]`` (robot -> polyline, um) seen after ``pushes[k]``.

    Returns the model to plan with next (``model`` itself when the fit is not adopted) and the
    fit's numbers. ``pushes`` and ``observations`` must be as long as each other and not empty.
    """
    if not pushes or len(pushes) != len(observations):
        raise ValueError(f"expected one observation per push, got {len(observations)} for {len(pushes)}")
    result = fit(
        model.with_pushes(pushes),
        list(observations),
        readings=[model.params.reading],
        evaluations=evaluations,
        engine=engine,
    )
    best = result.best
    refit = Refit(
        alpha=float(best.params["alpha"]),
        threshold=float(best.params["threshold"]),
        before_um=float(result.before_um),
        after_um=float(best.distance_um),
        adopted=adopts(float(result.before_um), float(best.distance_um)),
    )
    if not refit.adopted:
        return model, refit
    return model.with_params(model.params.with_changes(alpha=refit.alpha, threshold=refit.threshold)), refit
