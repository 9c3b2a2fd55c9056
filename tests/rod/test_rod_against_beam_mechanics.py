"""The rod reference against mechanics, not against itself.

- a cantilever with a small tip displacement against Euler-Bernoulli,
  ``delta = F L^3 / (3 EI)``, with ``F`` the solver's reaction at the tip;
- large deflections against the elastica of a tip-loaded cantilever, as
  tabulated by Bisshopp & Drucker (1945), "Large deflection of cantilever
  beams", Quart. Appl. Math. 3, 272-275 (Table 1: load ``P L^2 / EI`` ->
  vertical ``y/L`` and horizontal ``(L - x)/L`` tip deflection); the table is
  first checked here against an independent shooting solution of the
  elastica ODE;
- a rod dragged along its axis on a Coulomb substrate: the tension grows
  linearly at ``f = mu q`` per length from the free end, and, for an
  extensible bar pulled at one end by ``U``, only the length
  ``a = sqrt(2 EA U / f)`` is set in motion (the tension ``f (a - s)`` over
  it stretches it by ``f a^2 / (2 EA) = U``), with the pull ``f a``;
- convergence with the number of points (order measured);
- the time step enters only through the path's sampling.

Units: um, nN (EI in nN um^2).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from sim_core.files.scene import scene_from_dict
from sim_core.model.runner import SceneResult, run_scene
from tests.builders import scene_dict
from tests.conftest import SCENES

EI = 1000.0
REFERENCE_ROD = {"bending_stiffness_nN_um2": EI, "mu": 0.5, "normal_load_nN_per_um": 2.0}
"""EI / (mu q) = 1000 um^3: a bending length of 10 um."""
STIFF = {"bending_stiffness_nN_um2": EI, "stretch_stiffness_nN": 1e6}
"""Near-inextensible (strain about 1e-7): at large deflection the tip force is sensitive
to the rod's length (EA = 1e3 nN, a strain of 1e-4, already shifts it by 3 %)."""

# Bisshopp & Drucker (1945), Table 1: P L^2 / EI -> (y/L, (L - x)/L) at the tip.
BISSHOPP_DRUCKER = {
    1.0: (0.3017, 0.0564),
    2.0: (0.4935, 0.1606),
    5.0: (0.7138, 0.3876),
    10.0: (0.8106, 0.5550),
}


def rod_scene(
    polyline, rest, stress_index, path, *, pinned=(), rod=None, speed=25.0, dt=0.1, name="rod-test"
):
    block = {"bending_stiffness_nN_um2": EI} if rod is None else rod
    data = scene_dict(
        [{"name": "robot", "polyline_um": [list(p) for p in polyline], "pinned": list(pinned)}],
        [
            {"stress": [{"robot": "robot", "index": stress_index, "path_um": [list(p) for p in path]}]}
        ],
        name=name,
        model={
            "reading": "rod",
            "rest_length_um": rest,
            "speed_um_per_s": speed,
            "dt_s": dt,
            "rod": block,
        },
    )
    data["model"]["rod"] = block
    return scene_from_dict(data)


def cantilever(length_um: float, points: int, tip_um: tuple[float, float], rod=None) -> SceneResult:
    """A cantilever of free length ``length_um`` along x, clamped at the origin by two
    pins (the points at -l and 0), tip moved to ``tip_um``."""
    rest = length_um / (points - 1)
    scene = rod_scene([(-rest, 0.0), (length_um, 0.0)], rest, points, [tip_um], pinned=(0, 1), rod=rod)
    result = run_scene(scene)
    assert result.pushes[0].reason == "equilibrium"
    assert len(result.state.positions) == points + 1
    return result


def elastica_tip(load: float) -> tuple[float, float]:
    """Tip (x/L, y/L) of a clamped elastica under a vertical tip load ``P L^2 / EI``:
    theta'' = -load cos(theta), theta(0) = 0, theta'(1) = 0, solved by shooting."""

    def end(k0: float) -> np.ndarray:
        def rhs(_s, y):
            return [y[1], -load * math.cos(y[0]), math.cos(y[0]), math.sin(y[0])]

        return solve_ivp(rhs, (0.0, 1.0), [0.0, k0, 0.0, 0.0], rtol=1e-12, atol=1e-12).y[:, -1]

    k0 = brentq(lambda k: end(k)[1], 1e-9, load + 1e-9)
    tip = end(k0)
    return float(tip[2]), float(tip[3])


# ---- small deflection: Euler-Bernoulli


def test_cantilever_small_tip_displacement_matches_euler_bernoulli():
    """delta = F L^3 / (3 EI) with F the reaction at the tip: L = 100 um, delta = 1e-3 um.
    The discrete rod's error is 1 / (2 N^2) (N = 20 springs: 0.125 %)."""
    length, delta = 100.0, 1e-3
    result = cantilever(length, 21, (length, delta))
    push = result.pushes[0]
    force = push.reactions[push.stress[0]]
    expected = 3.0 * EI * delta / length**3
    assert force[1] == pytest.approx(expected * (1.0 + 1.0 / (2 * 20**2)) ** -1, rel=2e-4)
    assert force[1] == pytest.approx(expected, rel=2e-3)
    # The probe also holds the tip's x, so the bent rod is stretched by the tip's
    # shortening 3 delta^2 / (5 L): the probe pulls outward by EA 3 delta^2 / (5 L^2), second order.
    ea = result.scene.rod.stretch_for(length + length / 20)
    assert force[0] == pytest.approx(ea * 3 * delta**2 / (5 * length**2), rel=0.02)


def test_cantilever_shape_is_the_euler_bernoulli_cubic():
    """Deflection along the beam w(x) = delta x^2 (3L - x) / (2 L^3) (tip load)."""
    length, delta = 100.0, 1e-3
    result = cantilever(length, 41, (length, delta))
    pts = result.state.positions[1:]
    x = pts[:, 0]
    w = delta * x**2 * (3 * length - x) / (2 * length**3)
    assert np.abs(pts[:, 1] - w).max() < 2e-3 * delta


# ---- large deflection: the elastica


@pytest.mark.parametrize("load", sorted(BISSHOPP_DRUCKER))
def test_bisshopp_drucker_table_agrees_with_the_elastica_ode(load):
    """The cited table and an independent shooting solution agree to its 4 digits."""
    x, y = elastica_tip(load)
    ty, tx = BISSHOPP_DRUCKER[load]
    assert y == pytest.approx(ty, abs=6e-5)
    assert 1.0 - x == pytest.approx(tx, abs=6e-5)


@pytest.mark.slow  # fine rods solved over many steps
@pytest.mark.parametrize("load", [1.0, 2.0, 5.0, 10.0])
def test_large_deflection_matches_the_elastica(load):
    """Tip moved to the elastica's tip for P L^2 / EI = load (Bisshopp & Drucker's values,
    at full precision from the ODE: their 4 digits move the tip by 0.005 um, which shifts
    the force of a nearly inextensible rod by 1 %): the reaction is the vertical load
    P = load * EI / L^2 (within 1 % at 81 points), with no horizontal part."""
    length = 100.0
    x, y = elastica_tip(load)
    result = cantilever(length, 81, (length * x, length * y), rod=STIFF)
    push = result.pushes[0]
    force = push.reactions[push.stress[0]]
    p = load * EI / length**2
    assert force[1] == pytest.approx(p, rel=0.01)
    assert abs(force[0]) < 0.01 * p


def _elastica_error(points: int, load: float = 2.0) -> float:
    length = 100.0
    x, y = elastica_tip(load)
    result = cantilever(length, points, (length * x, length * y), rod=STIFF)
    push = result.pushes[0]
    force = push.reactions[push.stress[0]]
    p = load * EI / length**2
    return float(math.hypot(force[0], force[1] - p) / p)


@pytest.mark.slow  # fine rods solved over many steps
def test_convergence_with_the_number_of_points_is_second_order():
    """Error of the tip reaction against the elastica (P L^2 / EI = 2) for 10, 20, 40, 80
    springs: 22.5, 5.0, 1.27, 0.33 %, falling by about 4 each time the spacing halves
    (measured orders 2.17, 1.98, 1.94)."""
    errors = [_elastica_error(n + 1) for n in (10, 20, 40, 80)]
    orders = [math.log2(a / b) for a, b in itertools.pairwise(errors)]
    assert all(1.8 < p < 2.3 for p in orders), (errors, orders)
    assert errors[-1] < 4e-3


# ---- friction: a rod dragged along its axis


def _axial_drag(length, rest, pull_um, rod):
    n = round(length / rest)
    return run_scene(rod_scene([(0.0, 0.0), (length, 0.0)], rest, n, [(length + pull_um, 0.0)], rod=rod))


def test_whole_rod_dragged_tension_grows_linearly_at_mu_q():
    """Pulled along its axis far enough to slide as a whole: the pull is f L, and the tension
    at arc distance s from the free end is f s (f = mu q = 0.4 * 2.5 = 1 nN/um)."""
    rod = {"bending_stiffness_nN_um2": EI, "mu": 0.4, "normal_load_nN_per_um": 2.5}
    length = 100.0
    result = _axial_drag(length, 5.0, 10.0, rod)
    push = result.pushes[0]
    assert push.reason == "equilibrium"
    f = 1.0
    assert push.reactions[push.stress[0]][0] == pytest.approx(f * length, rel=1e-4)
    s_mid = 5.0 * (np.arange(20) + 0.5)
    assert push.tensions[:20] == pytest.approx(f * s_mid, rel=1e-4)
    # Every point slid the whole 10 um (the strain is below 1e-4).
    assert push.displacement_um == pytest.approx(10.0, abs=0.01)


def test_pulled_extensible_bar_sets_in_motion_only_the_length_set_by_friction():
    """EA = 1000 nN, f = 1 nN/um, end pulled by U = 2 um: a = sqrt(2 EA U / f) = 63.2 um of the
    200 um bar slides, the pull is f a = 63.2 nN, and the points beyond a do not move."""
    ea, f, pull = 1000.0, 1.0, 2.0
    rod = {"bending_stiffness_nN_um2": 1.0, "stretch_stiffness_nN": ea, "mu": 1.0, "normal_load_nN_per_um": f}
    length, rest = 200.0, 1.0
    result = _axial_drag(length, rest, pull, rod)
    push = result.pushes[0]
    a = math.sqrt(2 * ea * pull / f)
    assert push.reactions[push.stress[0]][0] == pytest.approx(f * a, rel=0.01)
    # Displacement at arc distance s from the pulled end: f (a - s)^2 / (2 EA) within a, 0 beyond.
    s = length - push.start[:, 0]
    expected = np.where(s < a, f * np.clip(a - s, 0, None) ** 2 / (2 * ea), 0.0)
    assert np.abs(push.displacement_um - expected).max() < 0.01
    moved = np.flatnonzero(push.displacement_um > 1e-3)
    assert length - rest * moved.min() == pytest.approx(a, abs=2 * rest)
    # Within the sliding length the tension falls linearly at f per length.
    inside = slice(int(moved.min()) + 5, 195)
    slope = np.polyfit(push.start[:-1, 0][inside], push.tensions[:-1][inside], 1)[0]
    assert slope == pytest.approx(f, rel=0.02)


# ---- time step


def _fig2a_rod(**model):
    from sim_core.files.scene import load_scene
    from sim_core.rod.params import rod_from_dict

    s = load_scene(SCENES / "fig2a.json")
    s = s.with_params(s.params.with_changes(**model)) if model else s
    return s.with_rod(
        rod_from_dict({"bending_stiffness_nN_um2": EI, "mu": 0.5, "normal_load_nN_per_um": 2.0})
    )


@pytest.mark.slow  # fine rods solved over many steps
def test_time_step_enters_only_through_the_path_sampling():
    """dt = 0.1 s at 25 um/s and dt = 0.05 s at 50 um/s sample the path alike: bit-identical.
    Halving the step length (2.5 -> 1.25 um) moves no point by more than 0.15 um (measured
    0.11 um, 0.2 % of the 50 um travel): the path's sampling, not the clock."""
    a = run_scene(_fig2a_rod()).state.positions
    b = run_scene(_fig2a_rod(dt_s=0.05, speed_um_per_s=50.0)).state.positions
    assert np.array_equal(a, b)
    c = run_scene(_fig2a_rod(speed_um_per_s=12.5)).state.positions
    assert np.abs(a - c).max() < 0.15


@pytest.mark.slow  # fine rods solved over many steps
def test_holding_still_creeps_only_by_the_regularisation():
    """The regularised friction lets a loaded point slip about eps (1e-3 um) per step: a
    live drag that holds Fig. 2A's stress point still for 200 steps after the push moves
    no point by more than 0.02 um (measured 0.013 um), far inside the deadband."""
    from sim_core.rod.push import RodPushRun
    from sim_core.rod.solver import RodModel

    scene = _fig2a_rod()
    state = scene.initial_state()
    run = RodPushRun(state, scene.params, RodModel(scene.initial_state(), scene.rod), [28], released=False)
    run.add_waypoint(0, (150.0, 60.0))
    for _ in range(20):
        run.step()
    before = state.positions.copy()
    for _ in range(200):
        run.step()
    assert not run.done
    creep = float(np.abs(state.positions - before).max())
    assert 0 < creep < 0.02
