"""The compiled kernel equals the plain reference path; the vectorised planning and
role classification equal their point-by-point definitions.

The reference copies of ``build_plan`` and ``classify`` below are the original
point-by-point implementations (as first committed in sim_core), kept here so
the vectorised versions in sim_core are checked against the definition.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Sequence

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sim_core.files.scene import load_scene
from sim_core.model.chain import ChainState, RobotSlice
from sim_core.model.params import ModelParams
from sim_core.model.push import PushRun
from sim_core.model.readings.registry import get_engine
from sim_core.model.readings.sweeps import SweepPlan, build_plan, relax_plain, stress_regions
from sim_core.model.roles import ACTIVE, PASSIVE, STRESS, THRESHOLD, classify
from sim_core.model.runner import run_scene
from tests.conftest import ROOT, SCENES, copy_state, examples

kernel = pytest.importorskip("sim_core.model.readings.kernel")
if kernel.compile_status() == "unavailable":
    pytest.skip("numba is not installed", allow_module_level=True)
from sim_core.model.readings import sweep_kernel  # noqa: E402  (only where numba is)

TOL_UM = 1e-9
HYP = settings(max_examples=examples(60), deadline=None, suppress_health_check=[HealthCheck.too_slow])


# --- reference copies of the point-by-point definitions -------------------------------


def nearest_stress(index: int, stress: Sequence[int]) -> int:
    """The definition the vectorised regions must meet: the stress point nearest to
    ``index`` along the chain (``stress`` sorted), a midway point to the lower one."""
    best = stress[0]
    for s in stress[1:]:
        if abs(s - index) < abs(best - index):
            best = s
    return best


def reference_build_plan(
    state: ChainState, stress: Sequence[int], threshold: float, two_sided: bool = False
) -> SweepPlan:
    rows: list[tuple[int, int, int]] = []
    back: list[tuple[int, int, int]] = []
    for robot in state.robots:
        own = sorted(s for s in stress if robot.start <= s < robot.stop)
        if not own:
            continue
        owner = {p: nearest_stress(p, own) for p in range(robot.start, robot.stop)}
        for s in own:
            for direction in (1, -1):
                p = s + direction
                run: list[int] = []  # free points since the stress point or the last pin
                while robot.start <= p < robot.stop and owner[p] == s and p not in own:
                    outer = p + direction
                    if not robot.start <= outer < robot.stop:
                        outer = -1
                    if not state.pinned[p]:
                        rows.append((p, p - direction, outer))
                        run.append(p)
                    else:  # a pin ends a run: follow sweeps it back from the pin
                        back.extend((q, q + direction, -1) for q in reversed(run))
                        run = []
                    p += direction
                if robot.start <= p < robot.stop:  # the side ends at another region
                    back.extend((q, q + direction, -1) for q in reversed(run))
    if not two_sided:
        rows += back
    rest_inner = np.array([state.rest_um[min(p, q)] for p, q, _ in rows], dtype=np.float64)
    rest_outer = np.array([state.rest_um[min(p, o)] if o >= 0 else 0.0 for p, _, o in rows], dtype=np.float64)
    return SweepPlan(
        point=np.array([r[0] for r in rows], dtype=np.int64),
        inner=np.array([r[1] for r in rows], dtype=np.int64),
        outer=np.array([r[2] for r in rows], dtype=np.int64),
        rest_inner=rest_inner,
        rest_outer=rest_outer,
        limit_inner=threshold * rest_inner,
        limit_outer=threshold * rest_outer,
    )


def reference_classify(
    state: ChainState, start: np.ndarray, current: np.ndarray, stress: Sequence[int], threshold: float
) -> tuple[np.ndarray, list[int]]:
    roles = np.full(len(start), PASSIVE, dtype=np.int8)
    u = current - start
    du = np.diff(u, axis=0)
    rel = np.sqrt(du[:, 0] * du[:, 0] + du[:, 1] * du[:, 1])
    limit = threshold * state.rest_um[:-1]
    threshold_points: list[int] = []
    for robot in state.robots:
        own = sorted(s for s in stress if robot.start <= s < robot.stop)
        for s in own:
            roles[s] = STRESS
        for s in own:
            for direction in (1, -1):
                side: list[int] = []
                p = s + direction
                while robot.start <= p < robot.stop and p not in own and nearest_stress(p, own) == s:
                    side.append(p)
                    p += direction
                last = -1
                prev = s
                for k, q in enumerate(side):
                    spring = min(prev, q)
                    if rel[spring] > limit[spring]:
                        last = k
                    prev = q
                if last >= 0:
                    roles[side[:last]] = ACTIVE
                    roles[side[last]] = THRESHOLD
                    threshold_points.append(side[last])
    return roles, sorted(threshold_points)


# --- generated inputs ---------------------------------------------------------------


@st.composite
def chains(draw: st.DrawFn) -> tuple[ChainState, list[int]]:
    """One to three robots of 1..40 points (wavy lines), some pins, 1..4 free stress points."""
    n_robots = draw(st.integers(1, 3))
    parts, rests, pins, slices = [], [], [], []
    start = 0
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    for r in range(n_robots):
        n = draw(st.integers(1, 40))
        rest = rng.uniform(1.0, 10.0, size=n - 1)
        angle = np.cumsum(rng.normal(0.0, 0.3, size=max(n - 1, 0)))
        steps = np.column_stack([np.cos(angle), np.sin(angle)]) * rest[:, None]
        pts = (
            np.vstack([[0.0, 20.0 * r], 20.0 * r + np.cumsum(steps, axis=0)])
            if n > 1
            else np.array([[0.0, 0.0]])
        )
        parts.append(pts)
        rests.append(np.append(rest, np.nan))
        pins.append(rng.random(n) < draw(st.sampled_from([0.0, 0.1, 0.3])))
        slices.append(RobotSlice(f"r{r}", start, n))
        start += n
    state = ChainState(np.concatenate(parts), np.concatenate(rests), np.concatenate(pins), slices)
    free = [i for i in range(start) if not state.pinned[i]]
    if not free:
        state.pinned[0] = False
        free = [0]
    stress = draw(st.lists(st.sampled_from(free), min_size=1, max_size=min(4, len(free)), unique=True))
    return state, stress


readings = st.sampled_from(["follow", "two-sided"])
alphas = st.sampled_from([0.05, 0.2, 0.5, 0.9, 1.0])
thresholds = st.sampled_from([0.0, 0.01, 0.05, 0.2, 0.5])


def assert_close(a: np.ndarray, b: np.ndarray) -> None:
    assert a.shape == b.shape
    err = np.abs(a - b)
    assert np.all(np.isnan(a) == np.isnan(b))
    assert np.nanmax(err, initial=0.0) <= TOL_UM


# --- kernel against plain -----------------------------------------------------------


def test_auto_engine_is_the_compiled_kernel() -> None:
    for reading in ("follow", "two-sided"):
        assert get_engine("auto", reading) is sweep_kernel.relax_compiled
        assert get_engine("compiled", reading) is sweep_kernel.relax_compiled
        assert get_engine("plain", reading) is relax_plain


@pytest.mark.slow  # every paper scene on both engines
@pytest.mark.parametrize("scene_file", sorted(p.name for p in SCENES.glob("*.json")))
@pytest.mark.parametrize("reading", ["follow", "two-sided"])
def test_kernel_matches_plain_on_the_paper_scenes(scene_file: str, reading: str) -> None:
    scene = load_scene(SCENES / scene_file)
    scene = scene.with_params(scene.params.with_changes(reading=reading, max_steps=3000))
    plain = run_scene(scene, engine="plain")
    fast = run_scene(scene, engine="compiled")
    assert [(p.steps, p.reason) for p in fast.pushes] == [(p.steps, p.reason) for p in plain.pushes]
    for a, b in zip(plain.pushes, fast.pushes):
        assert_close(a.final, b.final)
        assert np.array_equal(a.roles, b.roles)


@HYP
@given(
    chain=chains(),
    reading=readings,
    alpha=alphas,
    threshold=thresholds,
    substeps=st.integers(1, 12),
    kick=st.floats(-30.0, 30.0),
)
def test_kernel_matches_plain_on_generated_chains(
    chain: tuple[ChainState, list[int]],
    reading: str,
    alpha: float,
    threshold: float,
    substeps: int,
    kick: float,
) -> None:
    state, stress = chain
    plan, _ = build_plan(state, stress, threshold, two_sided=reading == "two-sided")
    pos = state.positions.copy()
    for k, s in enumerate(stress):  # move the stress points, as a time step does
        pos[s] += (kick, 0.5 * kick * (-1) ** k)
    a, b = pos.copy(), pos.copy()
    assert plan.two_sided == (reading == "two-sided")
    relax_plain(a, plan, alpha, substeps)
    sweep_kernel.relax_compiled(b, plan, alpha, substeps)
    assert_close(a, b)


@pytest.mark.slow  # every paper scene on both engines
@settings(max_examples=examples(25), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(chain=chains(), reading=readings, alpha=alphas, threshold=thresholds, dx=st.floats(-20, 20))
def test_whole_push_matches_plain(
    chain: tuple[ChainState, list[int]], reading: str, alpha: float, threshold: float, dx: float
) -> None:
    state, stress = chain
    params = ModelParams(reading=reading, alpha=alpha, threshold=threshold, max_steps=400)
    runs = []
    for engine in ("plain", "compiled"):
        st_copy = copy_state(state)
        run = PushRun(st_copy, params, stress, engine=engine)
        for k, s in enumerate(stress):
            run.paths[k].add(state.positions[s] + (dx, 3.0 * k))
        runs.append(run.run())
    a, b = runs
    assert (a.steps, a.reason) == (b.steps, b.reason)
    assert_close(a.final, b.final)


@pytest.mark.parametrize(
    ("reading", "stress", "pins", "wavefront"),
    [
        ("follow", [700], [], True),
        ("follow", [700], [5, 1000], False),
        ("follow", [300, 1200], [], False),
        ("two-sided", [700], [5, 1000], True),
        ("two-sided", [300, 1200], [5, 1000], False),
    ],
)
def test_wavefront_order_is_used_only_where_it_reads_the_same_values(
    reading: str, stress: list[int], pins: list[int], wavefront: bool
) -> None:
    # Two-sided rows at the boundary between two stress points read each other across
    # the plan, and follow's return sweeps (from pins and region boundaries) write points
    # a second time: the kernel must fall back to the plain order there.
    state = ChainState.from_polylines([("r", [(0.0, 0.0), (7495.0, 0.0)], pins)], 5.0)
    two_sided = reading == "two-sided"
    plan, _ = build_plan(state, stress, 0.05, two_sided=two_sided)
    assert (
        sweep_kernel._wavefront_ok(len(state.positions), plan.point, plan.inner, plan.outer, two_sided)
        is wavefront
    )
    pos = state.positions.copy()
    for k, s in enumerate(stress):
        pos[s] += (3.0, 40.0 * (-1) ** k)
    a, b = pos.copy(), pos.copy()
    relax_plain(a, plan, 0.5, 10)
    sweep_kernel.relax_compiled(b, plan, 0.5, 10)
    assert np.array_equal(a, b)  # bit-identical, not just within 1e-9 um
    assert np.abs(a - pos).max() > 1.0  # the sweep moved the chain


def test_a_plan_pointing_outside_the_positions_is_refused() -> None:
    positions, plan = sweep_kernel._tiny_plan()
    bad = SweepPlan(**{**plan.__dict__, "inner": np.array([0, 7], dtype=np.int64), "two_sided": False})
    with pytest.raises(IndexError):
        sweep_kernel.relax_compiled(positions, bad, 0.5, 3)


def test_non_contiguous_positions_are_updated_in_place() -> None:
    scene = load_scene(SCENES / "fig2a.json")
    state = scene.initial_state()
    s = len(state.positions) - 1
    plan, _ = build_plan(state, [s], 0.05)
    pos_f = np.asfortranarray(state.positions.copy())
    pos_f[s] += (0.0, 10.0)
    kicked = pos_f.copy()
    ref = np.ascontiguousarray(pos_f).copy()
    relax_plain(ref, plan, 0.3, 10)
    same_array = pos_f
    sweep_kernel.relax_compiled(pos_f, plan, 0.3, 10)
    assert pos_f is same_array and pos_f.flags.f_contiguous  # the caller's array, updated
    assert np.array_equal(pos_f, ref)
    # The kick was relaxed (the neighbour of the kicked end followed it), not left as it was.
    assert pos_f[s - 1, 1] > kicked[s - 1, 1] + 1.0


# --- vectorised planning and roles against their definitions ----------------------------


@HYP
@given(chain=chains(), threshold=thresholds, two_sided=st.booleans())
def test_build_plan_equals_the_point_by_point_definition(
    chain: tuple[ChainState, list[int]], threshold: float, two_sided: bool
) -> None:
    state, stress = chain
    plan, robots = build_plan(state, stress, threshold, two_sided=two_sided)
    ref = reference_build_plan(state, stress, threshold, two_sided)
    for field in ("point", "inner", "outer", "rest_inner", "rest_outer", "limit_inner", "limit_outer"):
        got, want = getattr(plan, field), getattr(ref, field)
        assert got.dtype == want.dtype, field
        assert np.array_equal(got, want), field
    assert {r.name for r in robots} == {state.robot_of(s).name for s in stress}


@HYP
@given(
    chain=chains(),
    threshold=thresholds,
    seed=st.integers(0, 2**32 - 1),
    sizes=st.sampled_from([(0.0, 0.01), (0.0, 1.0), (0.5, 3.0)]),
)
def test_classify_equals_the_point_by_point_definition(
    chain: tuple[ChainState, list[int]], threshold: float, seed: int, sizes: tuple[float, float]
) -> None:
    state, stress = chain
    rng = np.random.default_rng(seed)
    # Displacements that are constant over runs of points (springs with no relative
    # motion) with jumps of mixed sizes, so every role occurs.
    jumps = rng.choice(np.array(sizes), size=(len(state.positions), 2)) * rng.choice([-1, 1], size=(1, 2))
    jumps[rng.random(len(jumps)) < 0.6] = 0.0
    start = state.positions
    current = start + np.cumsum(jumps, axis=0)
    roles, thresholds_found = classify(state, start, current, stress, threshold)
    ref_roles, ref_thresholds = reference_classify(state, start, current, stress, threshold)
    assert roles.dtype == ref_roles.dtype
    assert np.array_equal(roles, ref_roles)
    assert thresholds_found == ref_thresholds


def test_classify_on_fig2a_names_a_threshold_point() -> None:
    result = run_scene(load_scene(SCENES / "fig2a.json"))
    push = result.pushes[0]
    ref_roles, ref_t = reference_classify(
        result.state, push.start, push.final, push.stress, result.scene.params.threshold
    )
    assert np.array_equal(push.roles, ref_roles) and push.threshold_points == ref_t
    assert len(push.threshold_points) == 1 and (push.roles == ACTIVE).any()


# --- the on-disk cache ----------------------------------------------------------------

_STATUS = (
    "import sim_core.model.readings.registry as k; a = k.compile_status(); k.warm_up(); "
    "b = k.compile_status(); print(a, b)"
)


def _python(code: str, env: dict[str, str]) -> str:
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


@pytest.mark.slow  # compiles the kernel twice in subprocesses
def test_cache_is_written_once_and_then_reported_as_cached(tmp_path: os.PathLike[str]) -> None:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    assert _python(_STATUS, env) == "needs-compile cached"
    assert any(p.suffix == ".nbi" for p in tmp_path.rglob("*"))  # numba's index file
    assert _python(_STATUS, env) == "cached cached"  # a second launch loads, no compile


def test_without_numba_auto_falls_back_to_plain() -> None:
    code = (
        "import sys; sys.modules['numba'] = None\n"
        "from sim_core.model.readings.registry import get_engine\n"
        "from sim_core.model.readings.sweeps import relax_plain\n"
        "import sim_core.model.readings.kernel as k\n"
        "k.warm_up()\n"
        "print(get_engine('auto') is relax_plain, k.compile_status())"
    )
    assert _python(code, dict(os.environ)) == "True unavailable"


def test_kernel_compiles_in_memory_where_no_cache_folder_can_be_found() -> None:
    # A function whose source file numba cannot locate stands in for a read-only
    # install run by a user without a home folder: caching is impossible there, and
    # the kernel must still compile (in memory) instead of failing at import.
    if kernel.numba is None:
        pytest.skip("numba is not installed")
    namespace: dict[str, object] = {}
    exec(compile("def add_one(x):\n    return x + 1\n", "<no file>", "exec"), namespace)
    compiled = kernel._jit(namespace["add_one"])
    assert compiled(41) == 42


@HYP
@given(chain=chains())
def test_stress_regions_give_every_point_to_its_nearest_stress_point(
    chain: tuple[ChainState, list[int]],
) -> None:
    state, stress = chain
    for robot in state.robots:
        own = sorted(s for s in stress if robot.start <= s < robot.stop)
        owner = {
            p: s for s, lo, hi in stress_regions(robot.start, robot.stop, stress) for p in range(lo, hi + 1)
        }
        if own:
            assert owner == {p: nearest_stress(p, own) for p in range(robot.start, robot.stop)}
        else:
            assert owner == {}
