"""The compiled rod energy (sim_core/rod/energy_kernel.py) gives the NumPy reference's numbers
bit for bit: value, gradient and banded Hessian, full and convex, on random rods (seeded),
and its pairwise sum is NumPy's at every edge of NumPy's blocking (8 running sums, blocks of
128, halves at a multiple of 8). A sum taken in another order, an FMA or a C-library atan2
would each change the last bit of some of these and fail here."""

from __future__ import annotations

import numpy as np
import pytest

from sim_core.rod import energy as rod_energy
from sim_core.rod import solver
from sim_core.rod.energy import RodLayout, energy, energy_compiled, energy_plain, load_kernel

kernel = load_kernel()
pytestmark = pytest.mark.skipif(kernel is None, reason="numba is not installed")


def random_rod(rng: np.random.Generator, m: int) -> tuple[np.ndarray, np.ndarray, RodLayout]:
    """A bent m-point rod, a start ``x0`` slipped by up to 1 um, random stiffnesses and friction."""
    x = np.cumsum(rng.normal(size=(m, 2)) * 5.0, axis=0)
    x0 = x + rng.normal(size=(m, 2)) * 10.0 ** rng.uniform(-6, 0)
    j0 = np.arange(max(m - 2, 0), dtype=np.int64)
    lay = RodLayout(
        points=np.arange(m),
        fixed=rng.random(m) < 0.1,
        s0=np.arange(m - 1, dtype=np.int64),
        rest_um=rng.uniform(3, 6, m - 1),
        k_stretch=rng.uniform(1, 1e6, m - 1),
        j0=j0,
        theta0=rng.uniform(-1, 1, len(j0)),
        k_bend=rng.uniform(1, 300, len(j0)),
        friction_force=rng.uniform(0, 5, m),
        eps_um=float(10.0 ** rng.uniform(-5, -1)),
    )
    return x, x0, lay


@pytest.mark.parametrize("m", [2, 3, 9, 39, 130, 300])
def test_energy_gradient_and_hessian_are_numpys_bit_for_bit(m: int) -> None:
    rng = np.random.default_rng(m)
    for _ in range(5):
        x, x0, lay = random_rod(rng, m)
        for order in (0, 1, 2):
            for convex in (False, True):
                got = energy_compiled(x, x0, lay, order, convex, kernel)
                want = energy_plain(x, x0, lay, order, convex)
                assert got[0] == want[0]
                for g, w in zip(got[1:], want[1:], strict=True):
                    assert (g is None) == (w is None)
                    if g is not None:
                        assert np.array_equal(g, w)


@pytest.mark.parametrize("n", [0, 1, 7, 8, 9, 15, 16, 127, 128, 129, 135, 136, 137, 256, 257, 1000, 4099])
def test_pairwise_sum_is_numpys_at_its_block_edges(n: int) -> None:
    rng = np.random.default_rng(n)
    a = rng.standard_normal(n + 3) * 10.0 ** rng.integers(-8, 8, n + 3)
    assert kernel is not None
    assert kernel._pairwise_sum(a, 3, n) == float(a[3:].sum())


def test_pinned_dofs_become_the_identity_as_in_numpy(monkeypatch: pytest.MonkeyPatch) -> None:
    """First, last and neighbouring DOFs pinned (rows reaching back past column 0 included)."""
    rng = np.random.default_rng(1)
    ab = rng.normal(size=(6, 20))
    fixed = np.zeros(20, bool)
    fixed[[0, 1, 4, 5, 19]] = True
    compiled = ab.copy()
    monkeypatch.setattr(solver, "compiled_kernel", lambda: kernel)
    solver._pin_dofs(compiled, fixed)
    monkeypatch.setattr(solver, "compiled_kernel", lambda: None)
    plain = ab.copy()
    solver._pin_dofs(plain, fixed)
    assert np.array_equal(compiled, plain)
    assert compiled[0, 4] == 1.0 and compiled[1, 3] == 0.0 and compiled[5, 0] == 0.0


def test_numpy_answers_the_first_plain_calls_then_the_kernel(monkeypatch: pytest.MonkeyPatch) -> None:
    """With PLAIN_CALLS 3: three evaluations in NumPy, the fourth compiled (a small rod run
    never loads numba); the numbers the same throughout."""
    monkeypatch.setattr(rod_energy, "PLAIN_CALLS", 3)
    monkeypatch.setattr(rod_energy, "_plain_calls", 0)
    used = []
    monkeypatch.setattr(rod_energy, "energy_plain", lambda *a: used.append("plain") or energy_plain(*a))
    compiled = energy_compiled
    monkeypatch.setattr(rod_energy, "energy_compiled", lambda *a: used.append("kernel") or compiled(*a))
    x, x0, lay = random_rod(np.random.default_rng(0), 9)
    values = [energy(x, x0, lay, 2) for _ in range(5)]
    assert used == ["plain"] * 3 + ["kernel"] * 2
    assert all(v[0] == values[0][0] and np.array_equal(v[2], values[0][2]) for v in values)
