"""The rod's step energy, gradient and banded Hessian compiled with numba (one call each).

The same arithmetic as :mod:`sim_core.rod.energy`, written out per element so
that a Newton iteration costs one compiled call instead of some forty NumPy
operations on arrays of a few dozen points (measured on Fig. 4B P, 39 points:
the NumPy evaluation took 80 % of a ``loop`` run). Every sum is taken in the
order NumPy takes it (its pairwise summation, :func:`_pairwise_sum`; the
Hessian's element blocks added pass by pass as :func:`energy._add_band` does),
and numba compiles without fastmath (no reassociation, no fused multiply-add),
so the results are bit-identical to the NumPy ones
(``tests/rod/test_rod_compiled_energy_is_bitwise.py``). The joints' turning
angles come in from NumPy: its vectorised ``arctan2`` differs from the C
library's ``atan2`` in the last bit for about 7 % of the arguments (measured on
this machine's AVX-512), enough to move a Newton path. Units: um and nN.

Imported only when a rod step is solved and numba is installed
(:func:`sim_core.rod.energy.energy`); without numba the NumPy code runs.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

numba: Any
try:
    import numba
except ImportError:  # energy.py then keeps to NumPy
    numba = None


def _jit(fn: Any) -> Any:
    if numba is None:
        return fn
    try:
        return numba.njit(cache=True, fastmath=False, nogil=True)(fn)
    except RuntimeError:  # no writable cache folder: compile in memory at every start
        return numba.njit(cache=False, fastmath=False, nogil=True)(fn)


PW_BLOCK = 128
"""NumPy's pairwise-summation block (``PW_BLOCKSIZE`` in its umath loops)."""


@_jit
def _block_sum(a: np.ndarray, lo: int, n: int) -> float:
    """``a[lo:lo + n].sum()`` for ``n`` up to :data:`PW_BLOCK`, in NumPy's order (8 running sums)."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r = np.empty(8)
    for j in range(8):
        r[j] = a[lo + j]
    i = 8
    while i < n - (n % 8):
        for j in range(8):
            r[j] += a[lo + i + j]
        i += 8
    res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@_jit
def _pairwise_sum(a: np.ndarray, lo: int, n: int) -> float:
    """``a[lo:lo + n].sum()`` in NumPy's order: blocks of :data:`PW_BLOCK` summed by
    :func:`_block_sum`, longer runs halved (at a multiple of 8) and the halves added.

    NumPy recurses; this walks the same tree with a stack (numba's recursion is not
    reliable across its on-disk cache)."""
    if n <= PW_BLOCK:
        return _block_sum(a, lo, n)
    los, lens, stage = np.empty(64, np.int64), np.empty(64, np.int64), np.zeros(64, np.int64)
    values = np.empty(64)
    los[0], lens[0], top, filled = lo, n, 1, 0
    while top > 0:
        i = top - 1
        start, k = los[i], lens[i]
        if k <= PW_BLOCK:
            values[filled] = _block_sum(a, start, k)
            filled += 1
            top -= 1
            continue
        half = k // 2
        half -= half % 8
        if stage[i] == 2:  # both halves summed: add them, left first
            values[filled - 2] = values[filled - 2] + values[filled - 1]
            filled -= 1
            top -= 1
            continue
        stage[i] += 1
        los[top], lens[top], stage[top] = (start, half, 0) if stage[i] == 1 else (start + half, k - half, 0)
        top += 1
    return values[0]


@_jit
def cross_dot(x: np.ndarray, j0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cross and dot product of the two edges at each joint ``j0 + 1`` of ``x`` (m, 2), um^2,
    as :func:`energy.turning_angles` forms them (its ``arctan2`` is left to NumPy)."""
    cross, dot = np.empty(len(j0)), np.empty(len(j0))
    for i in range(len(j0)):
        a, b, c = j0[i], j0[i] + 1, j0[i] + 2
        e1x, e1y = x[b, 0] - x[a, 0], x[b, 1] - x[a, 1]
        e2x, e2y = x[c, 0] - x[b, 0], x[c, 1] - x[b, 1]
        cross[i] = e1x * e2y - e1y * e2x
        dot[i] = e1x * e2x + e1y * e2y
    return cross, dot


@_jit
def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@_jit
def rod_energy(
    x: np.ndarray,
    x0: np.ndarray,
    s0: np.ndarray,
    rest: np.ndarray,
    k_stretch: np.ndarray,
    j0: np.ndarray,
    turn: np.ndarray,
    theta0: np.ndarray,
    k_bend: np.ndarray,
    friction: np.ndarray,
    eps: float,
    order: int,
    convex: bool,
    grad: np.ndarray,
    ab: np.ndarray,
) -> float:
    """``Pi`` at ``x`` (m, 2) whose joints turn by ``turn`` (rad, NumPy's arctan2: its SIMD
    arc tangent differs from the C library's in the last bit); with ``order >= 1`` its
    gradient into ``grad`` (m, 2, zeroed here), with ``order == 2`` the banded Hessian into
    ``ab`` (6, 2m, zeroed here)."""
    ns, nj, m = len(s0), len(j0), x.shape[0]
    e, d, s = np.empty((ns, 2)), np.empty(ns), np.empty(ns)
    terms = np.empty(max(ns, nj, m))
    for i in range(ns):
        e[i, 0] = x[s0[i] + 1, 0] - x[s0[i], 0]
        e[i, 1] = x[s0[i] + 1, 1] - x[s0[i], 1]
        d[i] = math.sqrt(e[i, 0] * e[i, 0] + e[i, 1] * e[i, 1])
        s[i] = d[i] - rest[i]
        terms[i] = k_stretch[i] * s[i] * s[i]
    value = 0.5 * _pairwise_sum(terms, 0, ns)
    e1, e2, dth = np.empty((nj, 2)), np.empty((nj, 2)), np.empty(nj)
    for i in range(nj):
        a, b, c = j0[i], j0[i] + 1, j0[i] + 2
        for k in range(2):
            e1[i, k] = x[b, k] - x[a, k]
            e2[i, k] = x[c, k] - x[b, k]
        dth[i] = _wrap(turn[i] - theta0[i])
        terms[i] = k_bend[i] * dth[i] * dth[i]
    value += 0.5 * _pairwise_sum(terms, 0, nj)
    u, slip = np.empty((m, 2)), np.empty(m)
    for i in range(m):
        u[i, 0] = x[i, 0] - x0[i, 0]
        u[i, 1] = x[i, 1] - x0[i, 1]
        slip[i] = math.sqrt(u[i, 0] * u[i, 0] + u[i, 1] * u[i, 1] + eps * eps)
        terms[i] = friction[i] * (slip[i] - eps)
    value += _pairwise_sum(terms, 0, m)
    if order == 0:
        return value
    n = np.empty((ns, 2))
    for i in range(ns):
        n[i, 0] = e[i, 0] / d[i]
        n[i, 1] = e[i, 1] / d[i]
    gth = _angle_gradient(e1, e2)
    _gradient(grad, s0, k_stretch, s, n, j0, k_bend, dth, gth, friction, slip, u)
    if order == 2:
        _hessian(ab, s0, k_stretch, s, d, n, j0, k_bend, dth, gth, e1, e2, friction, slip, u, convex)
    return value


@_jit
def _angle_gradient(e1: np.ndarray, e2: np.ndarray) -> np.ndarray:
    """d theta / d (a, b, c) per joint, (nj, 6), as :func:`energy._angle_gradient`."""
    nj = len(e1)
    gth = np.empty((nj, 6))
    for i in range(nj):
        r1 = e1[i, 0] * e1[i, 0] + e1[i, 1] * e1[i, 1]
        r2 = e2[i, 0] * e2[i, 0] + e2[i, 1] * e2[i, 1]
        g1x, g1y = e1[i, 1] / r1, -e1[i, 0] / r1
        g2x, g2y = -e2[i, 1] / r2, e2[i, 0] / r2
        gth[i, 0], gth[i, 1] = -g1x, -g1y
        gth[i, 2], gth[i, 3] = g1x - g2x, g1y - g2y
        gth[i, 4], gth[i, 5] = g2x, g2y
    return gth


@_jit
def _gradient(
    grad: np.ndarray,
    s0: np.ndarray,
    k_stretch: np.ndarray,
    s: np.ndarray,
    n: np.ndarray,
    j0: np.ndarray,
    k_bend: np.ndarray,
    dth: np.ndarray,
    gth: np.ndarray,
    friction: np.ndarray,
    slip: np.ndarray,
    u: np.ndarray,
) -> None:
    """The gradient into ``grad`` (m, 2), term after term in :func:`energy._gradient`'s order."""
    grad[:, :] = 0.0
    ns, nj = len(s0), len(j0)
    ge = np.empty((ns, 2))
    for i in range(ns):
        f = k_stretch[i] * s[i]
        ge[i, 0], ge[i, 1] = f * n[i, 0], f * n[i, 1]
    for k in range(2):  # one pass per NumPy statement: a point's terms add in that order
        for i in range(ns):
            grad[s0[i], k] -= ge[i, k]
    for k in range(2):
        for i in range(ns):
            grad[s0[i] + 1, k] += ge[i, k]
    for p in range(3):
        for k in range(2):
            for i in range(nj):
                grad[j0[i] + p, k] += (k_bend[i] * dth[i]) * gth[i, 2 * p + k]
    for i in range(len(slip)):
        f = friction[i] / slip[i]
        grad[i, 0] += f * u[i, 0]
        grad[i, 1] += f * u[i, 1]


@_jit
def _phi_hessian(ex: float, ey: float) -> tuple[float, float, float]:
    """(h00, h01, h11) of the direction angle's Hessian, as :func:`energy.phi_hessian`."""
    r = ex * ex + ey * ey
    r4 = r * r
    return 2.0 * ex * ey / r4, (ey * ey - ex * ex) / r4, -2.0 * ex * ey / r4


@_jit
def _hessian(
    ab: np.ndarray,
    s0: np.ndarray,
    k_stretch: np.ndarray,
    s: np.ndarray,
    d: np.ndarray,
    n: np.ndarray,
    j0: np.ndarray,
    k_bend: np.ndarray,
    dth: np.ndarray,
    gth: np.ndarray,
    e1: np.ndarray,
    e2: np.ndarray,
    friction: np.ndarray,
    slip: np.ndarray,
    u: np.ndarray,
    convex: bool,
) -> None:
    """The banded Hessian into ``ab`` (6, 2m), block family after family as :func:`energy._hessian`."""
    ab[:, :] = 0.0
    ns, nj = len(s0), len(j0)
    hs = np.empty((ns, 4, 4))
    for i in range(ns):
        coef = s[i] / d[i]
        if convex:
            coef = max(coef, 0.0)
        for a in range(2):
            for b in range(2):
                nn = n[i, a] * n[i, b]
                eye = 1.0 if a == b else 0.0
                h = k_stretch[i] * (nn + coef * (eye - nn))
                hs[i, a, b] = h
                hs[i, a + 2, b + 2] = h
                hs[i, a, b + 2] = -h
                hs[i, a + 2, b] = -h
    _add_band(ab, hs, s0)
    hb = np.empty((nj, 6, 6))
    for i in range(nj):
        for a in range(6):
            for b in range(6):
                hb[i, a, b] = k_bend[i] * (gth[i, a] * gth[i, b])
        if not convex:
            w = k_bend[i] * dth[i]
            p00, p01, p11 = _phi_hessian(e1[i, 0], e1[i, 1])
            q00, q01, q11 = _phi_hessian(e2[i, 0], e2[i, 1])
            h1 = ((p00, p01), (p01, p11))
            h2 = ((q00, q01), (q01, q11))
            for a in range(2):
                for b in range(2):
                    hb[i, a, b] += w * -h1[a][b]
                    hb[i, a, b + 2] += w * h1[a][b]
                    hb[i, a + 2, b] += w * h1[a][b]
                    hb[i, a + 2, b + 2] += w * (h2[a][b] - h1[a][b])
                    hb[i, a + 2, b + 4] += w * -h2[a][b]
                    hb[i, a + 4, b + 2] += w * -h2[a][b]
                    hb[i, a + 4, b + 4] += w * h2[a][b]
    _add_band(ab, hb, j0)
    for i in range(len(slip)):
        fs = friction[i] / slip[i]
        ux, uy = u[i, 0] / slip[i], u[i, 1] / slip[i]
        ab[0, 2 * i] += fs * (1.0 - ux * ux)
        ab[0, 2 * i + 1] += fs * (1.0 - uy * uy)
        ab[1, 2 * i] += -fs * ux * uy


@_jit
def _add_band(ab: np.ndarray, blocks: np.ndarray, first: np.ndarray) -> None:
    """Symmetric element blocks (n, k, k) added at DOFs ``2 first ..``, entry after entry
    over all elements (the order of :func:`energy._add_band`)."""
    k = blocks.shape[1]
    for a in range(k):
        for b in range(a + 1):
            for i in range(len(first)):
                ab[a - b, 2 * first[i] + b] += blocks[i, a, b]


@_jit
def pin_dofs(ab: np.ndarray, cols: np.ndarray) -> None:
    """Rows and columns of the fixed DOFs ``cols`` become the identity, as :func:`solver._pin_dofs`."""
    for k in range(ab.shape[0]):
        for c in cols:
            ab[k, c] = 0.0
            if c - k >= 0:
                ab[k, c - k] = 0.0
    for c in cols:
        ab[0, c] = 1.0
