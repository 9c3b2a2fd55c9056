"""The rod's incremental energy over one time step: value, gradient and banded Hessian.

For positions ``X`` (m, 2) of the solved points (um) and their positions
``X0`` at the start of the time step, the step minimises

    Pi(X) = sum_springs  EA / (2 l_i) * (d_i - l_i)^2                (stretching)
          + sum_joints   EI / (2 lb_j) * (theta_j - theta0_j)^2       (bending)
          + sum_points   f_i * (sqrt(|X_i - X0_i|^2 + eps^2) - eps)  (friction work)

where ``d_i`` is the current length of spring ``i`` and ``l_i`` its natural
length, ``theta_j`` the turning angle at joint ``j`` (the angle between its
two springs) and ``theta0_j`` its natural value, ``lb_j`` the joint's share
of the rod's length (half of each adjacent spring, except a spring held
between two pins, which is not elastic), ``f_i = mu * q * m_i`` the Coulomb
force of point ``i`` (``m_i`` its share of the length) and ``eps`` the
regularisation of the friction (the friction work ``f |slip|`` rounded off
over a slip of ``eps``). Units: um and nN, energies in nN um.

The Hessian couples each point with its neighbours and theirs, so in the
point-major order ``(x0, y0, x1, y1, ...)`` it is banded with five
sub-diagonals; it is returned in LAPACK's lower banded form (6, 2m)
``ab[k, c] = H[c + k, c]``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from types import ModuleType

import numpy as np

BANDS = 6
"""Rows of the lower banded Hessian (the diagonal and five below it)."""


@dataclass(frozen=True)
class RodLayout:
    """The discrete rod of one push: which points are solved and how they interact.

    All indices are local (into the solved points, 0 .. m-1).

    Attributes:
        points: flat state indices of the solved points (m,).
        fixed: (m,) True for points held where they are told (pins, stress points).
        s0: first point of each spring (its second is ``s0 + 1``).
        rest_um: natural length of each spring, um.
        k_stretch: ``EA / l`` per spring, nN/um.
        j0: first point of each joint (the joint is at ``j0 + 1``).
        theta0: natural turning angle per joint, rad.
        k_bend: ``EI / lb`` per joint, nN um.
        friction_force: Coulomb force per point when sliding, nN.
        eps_um: friction regularisation, um.
    """

    points: np.ndarray
    fixed: np.ndarray
    s0: np.ndarray
    rest_um: np.ndarray
    k_stretch: np.ndarray
    j0: np.ndarray
    theta0: np.ndarray
    k_bend: np.ndarray
    friction_force: np.ndarray
    eps_um: float

    @property
    def size(self) -> int:
        """Number of solved points."""
        return len(self.points)


def turning_angles(points_um: np.ndarray, j0: np.ndarray) -> np.ndarray:
    """Signed turning angle (rad, in (-pi, pi]) at joints ``j0 + 1`` of (m, 2) points."""
    e1 = points_um[j0 + 1] - points_um[j0]
    e2 = points_um[j0 + 2] - points_um[j0 + 1]
    cross = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    dot = e1[:, 0] * e2[:, 0] + e1[:, 1] * e2[:, 1]
    return np.arctan2(cross, dot)


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2.0 * np.pi) - np.pi


def _add_band(ab: np.ndarray, blocks: np.ndarray, start: np.ndarray) -> None:
    """Add symmetric element matrices ``blocks`` (n, k, k) at DOFs ``start .. start + k - 1``.

    For one (row, column) pair the target columns of different elements are
    distinct (elements start at distinct points), so plain fancy-index
    addition accumulates correctly.
    """
    k = blocks.shape[1]
    for a in range(k):
        for b in range(a + 1):
            ab[a - b, start + b] += blocks[:, a, b]


def phi_hessian(e: np.ndarray) -> np.ndarray:
    """Hessian (n, 2, 2) of the direction angle atan2(e_y, e_x) with respect to ``e``."""
    ex, ey = e[:, 0], e[:, 1]
    r4 = (ex * ex + ey * ey) ** 2
    h = np.empty((len(e), 2, 2))
    h[:, 0, 0] = 2.0 * ex * ey / r4
    h[:, 0, 1] = h[:, 1, 0] = (ey * ey - ex * ex) / r4
    h[:, 1, 1] = -2.0 * ex * ey / r4
    return h


@dataclass
class _Terms:
    """The quantities of one evaluation that the gradient and the Hessian reuse."""

    e: np.ndarray  # spring vectors (ns, 2), um
    d: np.ndarray  # spring lengths (ns,), um
    s: np.ndarray  # stretch d - rest (ns,), um
    e1: np.ndarray  # first edge of each joint (nj, 2), um
    e2: np.ndarray  # second edge of each joint (nj, 2), um
    dth: np.ndarray  # turning angle minus its rest value (nj,), rad
    u: np.ndarray  # displacement over the step (m, 2), um
    slip: np.ndarray  # regularised slip length (m,), um


def _value(x: np.ndarray, x0: np.ndarray, lay: RodLayout) -> tuple[float, _Terms]:
    """``Pi`` (stretching + bending + friction work) and the terms it was made of."""
    # Stretching.
    e = x[lay.s0 + 1] - x[lay.s0]
    d = np.sqrt(e[:, 0] * e[:, 0] + e[:, 1] * e[:, 1])
    s = d - lay.rest_um
    value = 0.5 * float((lay.k_stretch * s * s).sum())
    # Bending.
    a, b, c = x[lay.j0], x[lay.j0 + 1], x[lay.j0 + 2]
    e1, e2 = b - a, c - b
    cross = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    dot = e1[:, 0] * e2[:, 0] + e1[:, 1] * e2[:, 1]
    dth = _wrap(np.arctan2(cross, dot) - lay.theta0)
    value += 0.5 * float((lay.k_bend * dth * dth).sum())
    # Friction work over the step.
    u = x - x0
    slip = np.sqrt(u[:, 0] * u[:, 0] + u[:, 1] * u[:, 1] + lay.eps_um * lay.eps_um)
    value += float((lay.friction_force * (slip - lay.eps_um)).sum())
    return value, _Terms(e, d, s, e1, e2, dth, u, slip)


def _angle_gradient(t: _Terms) -> np.ndarray:
    """d theta / d (a, b, c) per joint, (nj, 6)."""
    e1, e2 = t.e1, t.e2
    r1 = e1[:, 0] ** 2 + e1[:, 1] ** 2
    r2 = e2[:, 0] ** 2 + e2[:, 1] ** 2
    g1 = np.column_stack((e1[:, 1] / r1, -e1[:, 0] / r1))  # d theta / d e1
    g2 = np.column_stack((-e2[:, 1] / r2, e2[:, 0] / r2))  # d theta / d e2
    return np.hstack((-g1, g1 - g2, g2))


def _gradient(t: _Terms, lay: RodLayout, n: np.ndarray, gth: np.ndarray) -> np.ndarray:
    """The gradient of ``Pi`` as (m, 2)."""
    grad = np.zeros((lay.size, 2))
    ge = (lay.k_stretch * t.s)[:, None] * n
    # s0 (and j0) hold distinct points, so plain fancy-index addition accumulates (no
    # np.add.at, which is several times slower).
    grad[lay.s0] -= ge
    grad[lay.s0 + 1] += ge
    gb = (lay.k_bend * t.dth)[:, None] * gth
    grad[lay.j0] += gb[:, 0:2]
    grad[lay.j0 + 1] += gb[:, 2:4]
    grad[lay.j0 + 2] += gb[:, 4:6]
    grad += (lay.friction_force / t.slip)[:, None] * t.u
    return grad


def _hessian(t: _Terms, lay: RodLayout, n: np.ndarray, gth: np.ndarray, convex: bool) -> np.ndarray:
    """The banded Hessian of ``Pi`` (6, 2m)."""
    ab = np.zeros((BANDS, 2 * lay.size))
    # Stretching: k (n n^T + (s / d) (I - n n^T)) on e, mapped to the spring's two points.
    coef = t.s / t.d
    if convex:
        coef = np.maximum(coef, 0.0)
    nn = n[:, :, None] * n[:, None, :]
    he = lay.k_stretch[:, None, None] * (nn + coef[:, None, None] * (np.eye(2)[None] - nn))
    hs = np.empty((len(he), 4, 4))
    hs[:, :2, :2] = he
    hs[:, 2:, 2:] = he
    hs[:, :2, 2:] = -he
    hs[:, 2:, :2] = -he
    _add_band(ab, hs, 2 * lay.s0)
    # Bending: k (g g^T + dtheta * d2theta).
    hb = lay.k_bend[:, None, None] * (gth[:, :, None] * gth[:, None, :])
    if not convex:
        h1, h2 = phi_hessian(t.e1), phi_hessian(t.e2)
        w = (lay.k_bend * t.dth)[:, None, None]
        hb[:, 0:2, 0:2] += w * -h1
        hb[:, 0:2, 2:4] += w * h1
        hb[:, 2:4, 0:2] += w * h1
        hb[:, 2:4, 2:4] += w * (h2 - h1)
        hb[:, 2:4, 4:6] += w * -h2
        hb[:, 4:6, 2:4] += w * -h2
        hb[:, 4:6, 4:6] += w * h2
    _add_band(ab, hb, 2 * lay.j0)
    # Friction: f / s (I - u u^T / s^2) per point.
    fs = lay.friction_force / t.slip
    uu = t.u / t.slip[:, None]
    ab[0, 0::2] += fs * (1.0 - uu[:, 0] * uu[:, 0])
    ab[0, 1::2] += fs * (1.0 - uu[:, 1] * uu[:, 1])
    ab[1, 0::2] += -fs * uu[:, 0] * uu[:, 1]
    return ab


def energy(
    x: np.ndarray, x0: np.ndarray, lay: RodLayout, order: int = 0, convex: bool = False
) -> tuple[float, np.ndarray | None, np.ndarray | None]:
    """``Pi`` at positions ``x`` (m, 2); with ``order >= 1`` its gradient (2m,), with
    ``order == 2`` the banded Hessian (6, 2m).

    ``convex=True`` drops the parts of the element Hessians that can make them
    indefinite (compressed springs, the curvature of the turning angle), the
    usual fallback when the full Hessian is not positive definite.

    Compiled (:mod:`sim_core.rod.energy_kernel`, the same numbers bit for bit) once
    :data:`PLAIN_CALLS` evaluations were made in this process and numba is installed,
    else :func:`energy_plain`.
    """
    kernel = compiled_kernel()
    if kernel is None:
        return energy_plain(x, x0, lay, order, convex)
    return energy_compiled(x, x0, lay, order, convex, kernel)


PLAIN_CALLS = 2000
"""Evaluations made in NumPy before the compiled kernel is loaded. Loading it costs 1.3 s
of CPU from numba's disk cache and 11 s on a first compile (measured at load 18), more
than a small rod run takes in NumPy (Fig. 2A: 0.15 s, about 600 evaluations; the sandbox's
rod ghost); a long one (a letter: 5,000 to 7,000) switches after some 1 s and then runs
7 times faster. The numbers are the same either way, so where it switches does not show."""
_plain_calls = 0


def compiled_kernel() -> ModuleType | None:
    """The compiled kernel once :data:`PLAIN_CALLS` calls of this function were answered
    None (each caller then uses NumPy), None where numba is not installed."""
    global _plain_calls
    if _plain_calls < PLAIN_CALLS:
        _plain_calls += 1
        return None
    return load_kernel()


@functools.cache
def load_kernel() -> ModuleType | None:
    """:mod:`sim_core.rod.energy_kernel` when numba is installed (imported on first use, so
    importing the rod room loads no numba), else None."""
    from . import energy_kernel

    return energy_kernel if energy_kernel.numba is not None else None


def energy_compiled(
    x: np.ndarray, x0: np.ndarray, lay: RodLayout, order: int, convex: bool, kernel: ModuleType
) -> tuple[float, np.ndarray | None, np.ndarray | None]:
    """:func:`energy` through the compiled ``kernel`` (:func:`load_kernel`)."""
    grad = np.empty((lay.size, 2)) if order >= 1 else _NO_GRAD
    ab = np.empty((BANDS, 2 * lay.size)) if order == 2 else _NO_HESSIAN
    x = np.ascontiguousarray(x, dtype=np.float64)
    value = kernel.rod_energy(
        x,
        np.ascontiguousarray(x0, dtype=np.float64),
        lay.s0,
        lay.rest_um,
        lay.k_stretch,
        lay.j0,
        np.arctan2(*kernel.cross_dot(x, lay.j0)),
        lay.theta0,
        lay.k_bend,
        lay.friction_force,
        float(lay.eps_um),
        order,
        convex,
        grad,
        ab,
    )
    if order == 0:
        return value, None, None
    return value, grad.reshape(-1), (ab if order == 2 else None)


_NO_GRAD = np.empty((0, 2))
_NO_HESSIAN = np.empty((BANDS, 0))


def energy_plain(
    x: np.ndarray, x0: np.ndarray, lay: RodLayout, order: int = 0, convex: bool = False
) -> tuple[float, np.ndarray | None, np.ndarray | None]:
    """:func:`energy` in NumPy (the reference the compiled kernel is checked against)."""
    value, t = _value(x, x0, lay)
    if order == 0:
        return value, None, None
    n = t.e / t.d[:, None]
    gth = _angle_gradient(t)
    grad = _gradient(t, lay, n, gth)
    if order == 1:
        return value, grad.reshape(-1), None
    return value, grad.reshape(-1), _hessian(t, lay, n, gth, convex)
