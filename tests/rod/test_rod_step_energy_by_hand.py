"""The rod's step energy (sim_core.rod.energy) on rods of one to three points, against
values worked out by hand, and on a bent five-point rod against finite differences.

Units: um, nN; energies nN um. The banded Hessian is compared in full (every entry,
including the ones outside the band, which must be zero).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from sim_core.rod.energy import BANDS, RodLayout, energy, phi_hessian, turning_angles


def layout(
    m: int,
    *,
    rest=(),
    k_stretch=(),
    theta0=(),
    k_bend=(),
    friction=None,
    eps: float = 1e-3,
    fixed=None,
) -> RodLayout:
    """m points in a row: springs (i, i+1) for the given rests, joints at 1 .. for theta0."""
    ns, nj = len(rest), len(theta0)
    return RodLayout(
        points=np.arange(m),
        fixed=np.zeros(m, bool) if fixed is None else np.asarray(fixed, bool),
        s0=np.arange(ns, dtype=np.int64),
        rest_um=np.asarray(rest, float),
        k_stretch=np.asarray(k_stretch, float),
        j0=np.arange(nj, dtype=np.int64),
        theta0=np.asarray(theta0, float),
        k_bend=np.asarray(k_bend, float),
        friction_force=np.zeros(m) if friction is None else np.asarray(friction, float),
        eps_um=eps,
    )


def full(ab: np.ndarray) -> np.ndarray:
    """The symmetric matrix of a lower banded one, ``ab[k, c] = H[c + k, c]``."""
    n = ab.shape[1]
    h = np.zeros((n, n))
    for k in range(ab.shape[0]):
        for c in range(n - k):
            h[c + k, c] = h[c, c + k] = ab[k, c]
    return h


def test_band_layout_is_six_rows():
    assert BANDS == 6
    _, _, ab = energy(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]), np.zeros((3, 2)), layout(3), order=2)
    assert ab.shape == (6, 6)


# ---- one spring


def test_stretched_spring_value_gradient_and_hessian():
    """Spring (0,0)-(3,4): d = 5, rest 4, k = EA/l = 2, n = (0.6, 0.8), s = 1.
    Pi = k s^2 / 2 = 1; dPi/dx1 = k s n = (1.2, 1.6) = -dPi/dx0;
    on e the Hessian is k (n n^T + s/d (I - n n^T)) = [[0.976, 0.768], [0.768, 1.424]]."""
    lay = layout(2, rest=[4.0], k_stretch=[2.0])
    x = np.array([[0.0, 0.0], [3.0, 4.0]])
    value, grad, ab = energy(x, x.copy(), lay, order=2)
    assert value == pytest.approx(1.0, rel=1e-14)
    assert grad == pytest.approx([-1.2, -1.6, 1.2, 1.6], rel=1e-14)
    he = np.array([[0.976, 0.768], [0.768, 1.424]])
    assert full(ab) == pytest.approx(np.block([[he, -he], [-he, he]]), rel=1e-13)


def test_order_zero_and_one_return_what_was_asked():
    lay = layout(2, rest=[4.0], k_stretch=[2.0])
    x = np.array([[0.0, 0.0], [3.0, 4.0]])
    v0, g0, h0 = energy(x, x, lay)
    v1, g1, h1 = energy(x, x, lay, order=1)
    assert (g0, h0, h1) == (None, None, None)
    assert v0 == v1 == 1.0
    assert g1.shape == (4,)


def test_compressed_spring_convex_hessian_drops_the_negative_part():
    """Spring (0,0)-(3,0), rest 4, k = 3: s = -1, s/d = -1/3; the full Hessian on e is
    diag(k, k s/d) = diag(3, -1) (buckling direction negative); convex: diag(3, 0)."""
    lay = layout(2, rest=[4.0], k_stretch=[3.0])
    x = np.array([[0.0, 0.0], [3.0, 0.0]])
    value, grad, ab = energy(x, x, lay, order=2)
    assert value == pytest.approx(1.5)
    assert grad == pytest.approx([3.0, 0.0, -3.0, 0.0])
    he = np.diag([3.0, -1.0])
    assert full(ab) == pytest.approx(np.block([[he, -he], [-he, he]]), abs=1e-14)
    hc = np.diag([3.0, 0.0])
    convex = energy(x, x, lay, order=2, convex=True)[2]
    assert full(convex) == pytest.approx(np.block([[hc, -hc], [-hc, hc]]), abs=1e-14)
    # Stretched, the convex Hessian is the full one.
    y = np.array([[0.0, 0.0], [5.0, 0.0]])
    assert (energy(y, y, lay, order=2, convex=True)[2] == energy(y, y, lay, order=2)[2]).all()


# ---- one joint


def test_turning_angle_is_signed_left_positive():
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 1.0], [2.0, 0.0], [3.0, 0.0], [4.0, 0.0]])
    angles = turning_angles(pts, np.arange(4))
    assert angles == pytest.approx([math.pi / 4, -3 * math.pi / 4, math.pi / 2, 0.0], rel=1e-14)
    # Straight back is pi (not -pi): the range is (-pi, pi].
    assert turning_angles(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]]), np.arange(1))[0] == math.pi


def test_right_angle_joint_value_and_gradient():
    """a = (0,0), b = (1,0), c = (1,1): theta = pi/2 from a straight natural shape, K = 4.
    Pi = K theta^2 / 2 = pi^2 / 2; d theta/da = (0, 1) (a up turns e1 down), d theta/dc =
    (-1, 0) (c left turns e2 further left), d theta/db = -(d/da + d/dc) = (1, -1)."""
    lay = layout(3, theta0=[0.0], k_bend=[4.0])
    x = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    value, grad, _ = energy(x, x, lay, order=1)
    assert value == pytest.approx(math.pi**2 / 2, rel=1e-14)
    moment = 4.0 * math.pi / 2
    assert grad == pytest.approx(moment * np.array([0.0, 1.0, 1.0, -1.0, -1.0, 0.0]), rel=1e-14, abs=1e-14)


def test_joint_at_its_natural_angle_has_no_energy_or_moment():
    """Natural turning angle 0.5 rad, the rod at 0.5 rad: nothing (on any scale of the springs)."""
    lay = layout(3, theta0=[0.5], k_bend=[7.0])
    x = np.array([[0.0, 0.0], [2.0, 0.0], [2.0 + 3 * math.cos(0.5), 3 * math.sin(0.5)]])
    value, grad, _ = energy(x, x, lay, order=1)
    assert value == pytest.approx(0.0, abs=1e-28)
    assert np.abs(grad).max() < 1e-13


def test_bending_across_the_half_turn_takes_the_short_way():
    """Natural angle pi - 0.1, turned to -(pi - 0.1) (0.2 rad further, across +-pi): the
    bending energy is K 0.2^2 / 2, not K (2 pi - 0.2)^2 / 2."""
    k = 2.0
    lay = layout(3, theta0=[math.pi - 0.1], k_bend=[k])
    th = -(math.pi - 0.1)
    x = np.array([[0.0, 0.0], [1.0, 0.0], [1.0 + math.cos(th), math.sin(th)]])
    value = energy(x, x, lay)[0]
    assert value == pytest.approx(0.5 * k * 0.2**2, rel=1e-9)


def test_phi_hessian_of_the_direction_angle():
    """phi = atan2(y, x) at e = (1, 2): r^4 = 25, d2phi/dx2 = 2xy/r^4 = 4/25,
    d2phi/dxdy = (y^2 - x^2)/r^4 = 3/25, d2phi/dy2 = -4/25."""
    h = phi_hessian(np.array([[1.0, 2.0]]))[0]
    assert h == pytest.approx(np.array([[4.0, 3.0], [3.0, -4.0]]) / 25.0, rel=1e-14)


# ---- friction


def test_friction_work_value_gradient_and_hessian():
    """One point slipped by u = (3, 4) with eps = 12: sqrt(25 + 144) = 13, work f (13 - 12) = f;
    gradient f u / 13; Hessian f / 13 (I - u u^T / 169). f = 2.6 nN."""
    f = 2.6
    lay = layout(1, friction=[f], eps=12.0)
    x0 = np.array([[1.0, 1.0]])
    x = x0 + np.array([3.0, 4.0])
    value, grad, ab = energy(x, x0, lay, order=2)
    assert value == pytest.approx(f, rel=1e-14)
    assert grad == pytest.approx([f * 3 / 13, f * 4 / 13], rel=1e-14)
    h = f / 13 * (np.eye(2) - np.outer([3.0, 4.0], [3.0, 4.0]) / 169)
    assert full(ab) == pytest.approx(h, rel=1e-13)


def test_friction_does_no_work_without_slip_and_almost_all_when_sliding():
    """No slip: no work and no force. Slip 1 um >> eps = 1e-6: work f (1 - eps) to 1e-12."""
    lay = layout(2, friction=[1.5, 0.5], eps=1e-6)
    x0 = np.array([[0.0, 0.0], [5.0, 0.0]])
    value, grad, _ = energy(x0, x0, lay, order=1)
    assert value == 0.0 and not grad.any()
    x = x0 + np.array([[0.0, 1.0], [0.0, 0.0]])
    value, grad, _ = energy(x, x0, lay, order=1)
    assert value == pytest.approx(1.5 * (1.0 - 1e-6), rel=1e-12)
    assert grad == pytest.approx([0.0, 1.5, 0.0, 0.0], rel=1e-11)


# ---- everything at once, against finite differences


def bent_rod():
    """Five points, bent, springs stretched and compressed, natural angles not zero,
    friction with a slip comparable to eps. Seeded."""
    rng = np.random.default_rng(16)
    x0 = np.array([[0.0, 0.0], [5.0, 0.5], [9.5, 2.5], [14.0, 1.0], [18.0, -2.0]])
    x = x0 + rng.normal(0.0, 0.4, x0.shape)
    lay = layout(
        5,
        rest=[5.2, 4.6, 5.0, 4.9],
        k_stretch=[40.0, 30.0, 50.0, 20.0],
        theta0=[0.3, -0.5, 0.2],
        k_bend=[200.0, 150.0, 300.0],
        friction=[1.0, 2.0, 2.0, 2.0, 1.0],
        eps=0.3,
    )
    return x, x0, lay


def numeric_gradient(x, x0, lay, h=1e-6):
    g = np.zeros(x.size)
    for i in range(x.size):
        xp, xm = x.copy().reshape(-1), x.copy().reshape(-1)
        xp[i] += h
        xm[i] -= h
        g[i] = (energy(xp.reshape(-1, 2), x0, lay)[0] - energy(xm.reshape(-1, 2), x0, lay)[0]) / (2 * h)
    return g


def test_gradient_matches_finite_differences_on_a_bent_rod():
    x, x0, lay = bent_rod()
    grad = energy(x, x0, lay, order=1)[1]
    assert np.abs(grad).max() > 10  # far from equilibrium: every term contributes
    assert grad == pytest.approx(numeric_gradient(x, x0, lay), rel=1e-6, abs=1e-6)


def test_hessian_matches_finite_differences_of_the_gradient_on_a_bent_rod():
    x, x0, lay = bent_rod()
    h = 1e-6
    numeric = np.zeros((x.size, x.size))
    for i in range(x.size):
        xp, xm = x.copy().reshape(-1), x.copy().reshape(-1)
        xp[i] += h
        xm[i] -= h
        gp = energy(xp.reshape(-1, 2), x0, lay, order=1)[1]
        gm = energy(xm.reshape(-1, 2), x0, lay, order=1)[1]
        numeric[:, i] = (gp - gm) / (2 * h)
    ab = energy(x, x0, lay, order=2)[2]
    assert full(ab) == pytest.approx(numeric, rel=1e-5, abs=1e-5)


def test_convex_hessian_is_positive_semidefinite_where_the_full_one_is_not():
    x, x0, lay = bent_rod()
    x = x0 + 3.0 * (x - x0)  # far from the natural shape: the full Hessian is indefinite
    full_h = full(energy(x, x0, lay, order=2)[2])
    convex_h = full(energy(x, x0, lay, order=2, convex=True)[2])
    assert np.linalg.eigvalsh(full_h).min() < -1.0
    assert np.linalg.eigvalsh(convex_h).min() > -1e-9


def test_no_floating_point_warnings_on_straight_or_right_angled_rods():
    """A straight rod has zero second derivatives of its direction angles and no moment:
    the energy, gradient and both Hessians are computed without a divide-by-zero or
    invalid-value warning (a command would print it on stderr)."""
    lay = layout(3, rest=[1.0, 1.0], k_stretch=[5.0, 5.0], theta0=[0.0], k_bend=[4.0], friction=[1.0] * 3)
    for x in (
        np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]),
        np.array([[0.0, 0.0], [0.0, 1.0], [0.0, 2.0]]),
        np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]),
    ):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            for convex in (False, True):
                energy(x, x, lay, order=2, convex=convex)
