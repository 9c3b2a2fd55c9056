"""Model parameters of the spring-chain prediction method, validated.

All lengths are in micrometres (um), times in seconds (s). Defaults are the
paper's simulation baseline (rest length 5 um, 5 % deadband, N = 10
sub-steps, dt = 0.1 s).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from sim_core.errors import ParamError
from sim_core.model.readings import registry

DEFAULT_SPEED_UM_PER_S = 25.0
"""Default stress-point speed. At dt = 0.1 s it moves the stress point
2.5 um (half the baseline rest length) per time step, so no spring is
stretched by more than half a rest length between two relaxations and the
ten sub-steps of a time step can pull the chain after it; the Fig. 2A push of
50 um then takes 20 time steps (2 s of model time), comparable to the
probe and magnetic drags of the paper's experiments."""


MAX_COORDINATE_UM = 1e9
"""Largest coordinate accepted anywhere (1 km): beyond it squared distances lose
all precision, and no microscope sees that far."""

MAX_TIME_S = 1e9
"""Largest time accepted in a tracked path (about 30 years)."""

UPPER_LIMITS: dict[str, float] = {
    "rest_length_um": 1e6,
    "dt_s": 1e6,
    "speed_um_per_s": 1e9,
    "threshold": 100.0,
    "substeps": 100_000,
    "max_steps": 100_000_000,
    "tolerance_um": 1e6,
}
"""Upper bounds of the parameters: far beyond any useful value, they keep a
mistyped number from turning a run into an endless or overflowing one."""

ROD_READING = "rod"
"""The name of the mechanical reference (:mod:`sim_core.rod.reading` registers it): the scene
format ties the ``model.rod`` block to it and the comparison study holds the readings against it.
It is no spring-chain reading."""


def __getattr__(name: str) -> tuple[str, ...]:
    # READINGS and MODEL_READINGS are asked of the registry each time (a reading registered
    # at run time is included); "from sim_core.model.params import READINGS" still works.
    if name == "READINGS":
        return registry.chain_names()
    if name == "MODEL_READINGS":
        return registry.names()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dataclass(frozen=True)
class ModelParams:
    """Parameters of one prediction run.

    Attributes:
        reading: the name of a registered reading (:mod:`sim_core.model.readings.registry`;
            the shipped ones are described in docs/model.md).
        rest_length_um: spacing of the mass points, um (paper: 5).
        alpha: relaxation factor per sub-step, dimensionless, 0 < alpha <= 1
            (and at most the reading's own ``alpha_max``, 0.5 under ``net``);
            the fraction of a spring's excess length removed by one pull.
        threshold: deadband as a fraction of the rest length (paper: 0.05);
            a spring stretched by at most ``threshold * l`` exerts no pull.
        substeps: sub-steps N per time step (paper: 10).
        dt_s: time step, s (paper: 0.1).
        speed_um_per_s: stress-point speed along its path, um/s.
        max_steps: time-step limit per push; reaching it ends the push as
            not converged.
        tolerance_um: a push is also stationary when no point moved more
            than this in a whole time step (the two-sided fixed point).
    """

    reading: str = "net"
    rest_length_um: float = 5.0
    alpha: float = 0.5
    threshold: float = 0.05
    substeps: int = 10
    dt_s: float = 0.1
    speed_um_per_s: float = DEFAULT_SPEED_UM_PER_S
    max_steps: int = 100_000
    tolerance_um: float = 1e-9

    def __post_init__(self) -> None:
        problem = self.problem()
        if problem is not None:
            field, expected = problem
            raise ParamError("", field, expected)

    def problem(self) -> tuple[str, str] | None:
        """Return ``(field, expected)`` for the first invalid value, else None."""
        try:
            reading = registry.get(self.reading)
        except ValueError as err:
            return "reading", str(err)
        for name in ("rest_length_um", "dt_s", "speed_um_per_s"):
            value = getattr(self, name)
            if not _finite_number(value) or value <= 0:
                return name, f"expected a finite number > 0, got {value!r}"
        if not _finite_number(self.alpha) or not 0 < self.alpha <= 1:
            return "alpha", f"expected 0 < alpha <= 1, got {self.alpha!r}"
        too_large = reading.alpha_problem(self.alpha)
        if too_large is not None:
            return "alpha", too_large
        if not _finite_number(self.threshold) or self.threshold < 0:
            return "threshold", f"expected a finite number >= 0, got {self.threshold!r}"
        for name in ("substeps", "max_steps"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                return name, f"expected an integer >= 1, got {value!r}"
        if not _finite_number(self.tolerance_um) or self.tolerance_um < 0:
            return "tolerance_um", f"expected a finite number >= 0, got {self.tolerance_um!r}"
        for name, upper in UPPER_LIMITS.items():
            value = getattr(self, name)
            if value > upper:
                return name, f"expected at most {upper:g}, got {value!r}"
        return None

    @property
    def step_length_um(self) -> float:
        """How far a stress point advances along its path per time step, um."""
        return self.speed_um_per_s * self.dt_s

    def with_changes(self, **changes: Any) -> ModelParams:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The scene-file ``model`` object for these parameters."""
        return asdict(self)


PARAM_NAMES = tuple(f.name for f in fields(ModelParams))


def material_alpha(
    youngs_modulus_pa: float,
    poisson_ratio: float,
    density_kg_per_m3: float,
    area_um2: float,
    rest_length_um: float,
    dt_s: float,
) -> float:
    """The paper's material route to the relaxation factor.

    ``alpha = c * dt^2 / 2`` with ``c = k / (A * L * rho)`` and
    ``k = E / (2 (1 + nu))`` (the paper's "elastic coefficient", which is the
    shear modulus). ``A`` and ``L`` are converted from um to m so that
    ``E`` in Pa and ``rho`` in kg/m^3 are SI. The paper's formula is not
    dimensionless (``c * dt^2`` has units 1/m), so the result is only
    meaningful as a relaxation factor when it lands in (0, 1]; callers must
    check that (see :func:`sim_core.files.scene` for the error it gives).
    """
    k = youngs_modulus_pa / (2.0 * (1.0 + poisson_ratio))
    area_m2 = area_um2 * 1e-12
    length_m = rest_length_um * 1e-6
    c = k / (area_m2 * length_m * density_kg_per_m3)
    return c * dt_s * dt_s / 2.0


@dataclass(frozen=True, eq=False)
class Material(Mapping[str, float]):
    """A scene's material (``model.material``), from which the paper derives alpha.

    Also a read-only mapping of the scene file's field names to the values,
    which is what saving writes back (and what it compares equal to).
    """

    youngs_modulus_pa: float
    """Young's modulus E, Pa."""
    poisson_ratio: float
    """Poisson's ratio nu, dimensionless."""
    density_kg_per_m3: float
    """Density rho, kg/m^3."""
    area_um2: float
    """Cross-section area A, um^2."""

    def alpha(self, rest_length_um: float, dt_s: float) -> float:
        """The relaxation factor of :func:`material_alpha` for this material."""
        return material_alpha(
            self.youngs_modulus_pa,
            self.poisson_ratio,
            self.density_kg_per_m3,
            self.area_um2,
            rest_length_um,
            dt_s,
        )

    def __getitem__(self, key: str) -> float:
        if key not in MATERIAL_FIELDS:
            raise KeyError(key)
        return float(getattr(self, key))

    def __iter__(self) -> Iterator[str]:
        return iter(MATERIAL_FIELDS)

    def __len__(self) -> int:
        return len(MATERIAL_FIELDS)


MATERIAL_FIELDS = tuple(f.name for f in fields(Material))
"""The fields of ``model.material`` in a scene file, in file order."""


def _finite_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(float(value))
