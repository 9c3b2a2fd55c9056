"""Parameters of the mechanical reference model (``model.reading: "rod"``), validated.

The rod is a planar, nearly inextensible elastic rod lying on a substrate
with Coulomb friction (see ``docs/model.md``, section 8). Units: lengths in
um, forces in nN, so a bending stiffness is in nN um^2, a stretching
stiffness in nN and a load per length in nN/um. Conversions from SI:

- ``EI [nN um^2] = E [Pa] * I [um^4] * 1e-3``
- ``EA [nN] = E [Pa] * A [um^2] * 1e-3``
- ``weight per length [nN/um] = rho [kg/m^3] * g * A [um^2] * 1e-9``

A scene's ``model.rod`` block gives either ``bending_stiffness_nN_um2``
directly or ``youngs_modulus_pa`` with a ``cross_section``; the friction
law (only ``"coulomb"``) with ``mu`` and the normal load per length, given
directly (``normal_load_nN_per_um``) or as the weight of the cross-section
(``density_kg_per_m3``; in a liquid give the buoyant weight directly).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

GRAVITY_M_PER_S2 = 9.81

FRICTION_LAWS = ("coulomb",)
"""Friction laws the rod knows: Coulomb (force ``mu * normal load`` opposing
the slip, no motion below it), regularised as described in
:mod:`sim_core.rod.solver`."""

INEXTENSIBLE_FACTOR = 1e5
"""Default stretching stiffness, as a multiple of the largest force scale of
the scene (``max(f L, EI / L^2)``, ``f`` friction per length, ``L`` the
longest robot): keeps the strain below about 1e-5 (a robot sliding as a
whole carries at most ``f L`` of tension). Stiffer is closer to
inextensible but costs Newton iterations (Fig. 2A: 113 at 1e4, 146 at 1e5,
210 at 1e6) and at 1e7 the energy's rounding stops the line search."""

DEFAULT_REGULARISATION_UM = 1e-3
"""Slip per time step below which the friction force is rounded off (um)."""

DEFAULT_MAX_ITERATIONS = 200
"""Newton iterations allowed per time step before the push is reported not converged."""

DEFAULT_TOLERANCE_UM = 1e-8
"""A time step's equilibrium is reached when a Newton step moves no point more than this (um)."""

ROD_FIELDS = (
    "bending_stiffness_nN_um2",
    "youngs_modulus_pa",
    "cross_section",
    "stretch_stiffness_nN",
    "friction_law",
    "mu",
    "normal_load_nN_per_um",
    "density_kg_per_m3",
    "regularisation_um",
    "max_iterations",
    "tolerance_um",
)
CROSS_SECTION_FIELDS = ("width_um", "thickness_um", "diameter_um")

MAX_ITERATIONS_LIMIT = 100_000


class RodInputError(ValueError):
    """A bad ``model.rod`` value: ``field`` (below ``model.rod``) and what was expected."""

    def __init__(self, field: str, expected: str) -> None:
        super().__init__(f"{field}: {expected}")
        self.field = field
        self.expected = expected


@dataclass(frozen=True)
class RodParams:
    """Resolved rod parameters.

    Attributes:
        bending_stiffness: EI, nN um^2 (> 0).
        stretch_stiffness: EA, nN, or None for the default
            (:data:`INEXTENSIBLE_FACTOR`, see :meth:`stretch_for`).
        friction_law: ``"coulomb"``.
        mu: friction coefficient (>= 0).
        normal_load: normal load per length pressing the rod on
            the substrate, nN/um (>= 0).
        regularisation_um: slip per step over which the friction force is
            rounded off, um (> 0).
        max_iterations: Newton iterations allowed per time step.
        tolerance_um: equilibrium tolerance on a Newton step, um.
        spec: the block as the scene file gave it (written back on save).
    """

    bending_stiffness: float
    stretch_stiffness: float | None = None
    friction_law: str = "coulomb"
    mu: float = 0.0
    normal_load: float = 0.0
    regularisation_um: float = DEFAULT_REGULARISATION_UM
    max_iterations: int = DEFAULT_MAX_ITERATIONS
    tolerance_um: float = DEFAULT_TOLERANCE_UM
    spec: tuple[tuple[str, Any], ...] = ()

    @property
    def friction_per_length(self) -> float:
        """Coulomb friction force per length when sliding, ``mu * normal load``, nN/um."""
        return self.mu * self.normal_load

    def bending_length_um(self) -> float:
        """``(EI / f)^(1/3)``: the length over which bending and friction balance, um
        (infinite without friction)."""
        f = self.friction_per_length
        return math.inf if f <= 0 else (self.bending_stiffness / f) ** (1.0 / 3.0)

    def stretch_for(self, longest_robot_um: float) -> float:
        """The stretching stiffness EA (nN) used for robots up to ``longest_robot_um`` long."""
        if self.stretch_stiffness is not None:
            return self.stretch_stiffness
        length = longest_robot_um
        scale = max(self.friction_per_length * length, self.bending_stiffness / length**2)
        return INEXTENSIBLE_FACTOR * scale

    def to_dict(self) -> dict[str, Any]:
        """The scene-file ``model.rod`` block (as given)."""
        if self.spec:
            return {k: (dict(v) if isinstance(v, tuple) else v) for k, v in self.spec}
        out: dict[str, Any] = {"bending_stiffness_nN_um2": self.bending_stiffness}
        if self.stretch_stiffness is not None:
            out["stretch_stiffness_nN"] = self.stretch_stiffness
        out.update(friction_law=self.friction_law, mu=self.mu)
        out["normal_load_nN_per_um"] = self.normal_load
        return out

    def summary(self) -> dict[str, float]:
        """The resolved values (for result files), SI-free units as in the module docstring."""
        return {
            "bending_stiffness_nN_um2": self.bending_stiffness,
            "friction_per_length_nN_per_um": self.friction_per_length,
            "bending_length_um": self.bending_length_um(),
            "regularisation_um": self.regularisation_um,
        }


def _number(raw: dict[str, Any], key: str, *, positive: bool = False, minimum: float | None = None) -> float:
    value = raw[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RodInputError(key, f"expected a number, got {type(value).__name__} {value!r}")
    if not math.isfinite(value):
        raise RodInputError(key, f"expected a finite number, got {value!r}")
    if positive and not value > 0:
        raise RodInputError(key, f"expected a number > 0, got {value!r}")
    if minimum is not None and value < minimum:
        raise RodInputError(key, f"expected a number >= {minimum:g}, got {value!r}")
    if abs(value) > 1e30:
        raise RodInputError(key, f"expected at most 1e+30, got {value!r}")
    return float(value)


def _cross_section(raw: Any) -> tuple[float, float]:
    """Area (um^2) and in-plane second moment of area (um^4) of a cross-section block."""
    if not isinstance(raw, dict):
        raise RodInputError("cross_section", "expected an object {width_um, thickness_um} or {diameter_um}")
    for key in raw:
        if key not in CROSS_SECTION_FIELDS:
            raise RodInputError(
                f"cross_section.{key}", f"unknown field; expected one of {', '.join(CROSS_SECTION_FIELDS)}"
            )
    if "diameter_um" in raw:
        if len(raw) != 1:
            raise RodInputError("cross_section", "expected either diameter_um or width_um and thickness_um")
        d = _number(raw, "diameter_um", positive=True)
        return math.pi * d * d / 4.0, math.pi * d**4 / 64.0
    for key in ("width_um", "thickness_um"):
        if key not in raw:
            raise RodInputError(f"cross_section.{key}", "required field is missing")
    w = _number(raw, "width_um", positive=True)
    t = _number(raw, "thickness_um", positive=True)
    # Bending in the substrate plane: about the axis normal to the substrate.
    return w * t, t * w**3 / 12.0


def rod_from_dict(raw: Any) -> RodParams:
    """Validate a ``model.rod`` block; raise :class:`RodInputError` naming the field.

    Fields are checked in a fixed order (cross section, stiffness, friction, solver
    settings), so a block with several faults always names the same one first."""
    if not isinstance(raw, dict):
        raise RodInputError("", f"expected an object, got {type(raw).__name__}")
    for key in raw:
        if key not in ROD_FIELDS:
            raise RodInputError(key, f"unknown field; expected one of {', '.join(ROD_FIELDS)}")
    area = inertia = None
    if "cross_section" in raw:
        try:
            area, inertia = _cross_section(raw["cross_section"])
        except RodInputError as err:
            name = err.field if err.field.startswith("cross_section") else f"cross_section.{err.field}"
            raise RodInputError(name, err.expected) from None
    ei, stretch = _stiffness(raw, area, inertia)
    law, mu, load = _friction(raw, area)
    eps, tol, iterations = _solver_settings(raw)
    spec = tuple((k, tuple(v.items()) if isinstance(v, dict) else v) for k, v in raw.items())
    return RodParams(
        bending_stiffness=ei,
        stretch_stiffness=stretch,
        friction_law=law,
        mu=mu,
        normal_load=load,
        regularisation_um=eps,
        max_iterations=iterations,
        tolerance_um=tol,
        spec=spec,
    )


def _stiffness(raw: dict[str, Any], area: float | None, inertia: float | None) -> tuple[float, float | None]:
    """Bending stiffness EI (nN um^2) and stretch stiffness EA (nN, None: the default)."""
    if ("bending_stiffness_nN_um2" in raw) == ("youngs_modulus_pa" in raw):
        raise RodInputError(
            "bending_stiffness_nN_um2",
            "expected exactly one of bending_stiffness_nN_um2 or youngs_modulus_pa (with cross_section)",
        )
    stretch = None
    if "bending_stiffness_nN_um2" in raw:
        ei = _number(raw, "bending_stiffness_nN_um2")
        if not ei > 0:
            raise RodInputError(
                "bending_stiffness_nN_um2",
                f"expected EI > 0 (nN um^2), got {raw['bending_stiffness_nN_um2']!r}",
            )
    else:
        e = _number(raw, "youngs_modulus_pa")
        if not e > 0:
            raise RodInputError("youngs_modulus_pa", f"expected E > 0 (Pa), got {raw['youngs_modulus_pa']!r}")
        if area is None or inertia is None:
            raise RodInputError("cross_section", "required with youngs_modulus_pa")
        ei = e * inertia * 1e-3
        stretch = e * area * 1e-3
    if "stretch_stiffness_nN" in raw:
        stretch = _number(raw, "stretch_stiffness_nN", positive=True)
    return ei, stretch


def _friction(raw: dict[str, Any], area: float | None) -> tuple[str, float, float]:
    """The friction law, its coefficient mu and the normal load per length (nN/um)."""
    law = raw.get("friction_law", "coulomb")
    if law not in FRICTION_LAWS:
        raise RodInputError("friction_law", f"expected one of {', '.join(FRICTION_LAWS)}, got {law!r}")
    mu = 0.0
    if "mu" in raw:
        mu = _number(raw, "mu")
        if mu < 0:
            raise RodInputError("mu", f"expected a friction coefficient >= 0, got {raw['mu']!r}")
    if "normal_load_nN_per_um" in raw and "density_kg_per_m3" in raw:
        raise RodInputError("normal_load_nN_per_um", "give either normal_load_nN_per_um or density_kg_per_m3")
    load = 0.0
    if "normal_load_nN_per_um" in raw:
        load = _number(raw, "normal_load_nN_per_um")
        if load < 0:
            raise RodInputError(
                "normal_load_nN_per_um",
                f"expected a load per length >= 0 (nN/um), got {raw['normal_load_nN_per_um']!r}",
            )
    elif "density_kg_per_m3" in raw:
        rho = _number(raw, "density_kg_per_m3", minimum=0)
        if area is None:
            raise RodInputError("cross_section", "required with density_kg_per_m3 (the weight is rho g A)")
        load = rho * GRAVITY_M_PER_S2 * area * 1e-9
    elif mu > 0:
        raise RodInputError("normal_load_nN_per_um", "required with mu > 0 (or density_kg_per_m3)")
    return law, mu, load


def _solver_settings(raw: dict[str, Any]) -> tuple[float, float, int]:
    """The slip regularisation (um), the tolerance (um) and the iteration limit."""
    eps = (
        _number(raw, "regularisation_um", positive=True)
        if "regularisation_um" in raw
        else DEFAULT_REGULARISATION_UM
    )
    tol = _number(raw, "tolerance_um", positive=True) if "tolerance_um" in raw else DEFAULT_TOLERANCE_UM
    iterations = raw.get("max_iterations", DEFAULT_MAX_ITERATIONS)
    if isinstance(iterations, float) and iterations.is_integer():
        iterations = int(iterations)
    if (
        isinstance(iterations, bool)
        or not isinstance(iterations, int)
        or not 1 <= iterations <= MAX_ITERATIONS_LIMIT
    ):
        raise RodInputError(
            "max_iterations", f"expected an integer 1..{MAX_ITERATIONS_LIMIT}, got {iterations!r}"
        )
    return eps, tol, iterations
