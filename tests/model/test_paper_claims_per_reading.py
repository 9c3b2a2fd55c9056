"""The paper's qualitative claims, checked on its own scenarios under every reading.

For every claim and reading a test either shows that the claim holds or pins
down the measured (non-)behaviour that ``docs/model.md`` ("Claims table")
documents, so the document cannot silently go out of date. The measures are
defined here and, in the same words, in ``docs/model.md``:

- *displacement* of a point: distance (um) from its position when the push
  started to its position when the push ended (or at a frame).
- *arc distance* from the stress point: distance along the initial chain,
  the sum of the rest lengths between the two points (um).
- *largest rise* of displacement with distance: walking outward from the
  stress point on each side, the largest amount (um) by which a point's
  displacement exceeds the smallest displacement of any point nearer to the
  stress point. Zero means displacement never grows with distance.
- *exponential fit*: least squares of ln(displacement) against arc distance
  over the active points; "roughly exponential" means slope < 0 and R^2 >= 0.95.
- *peak curvature*: the largest, over interior points, of the turning angle
  (rad) between the point's two springs divided by the mean of their
  lengths (1/um).
- *largest joint angle*: the largest turning angle at one point, degrees
  (large = poor geometric continuity, a coarse shape).
- *drag* of a point X by push k: X's final position after push k minus its
  final position after a zero-travel push at the same stress point from the
  same state (the stress point held still while the chain relaxes). This
  separates what the push does from what relaxing the chain does anyway.
  A peak is *dragged* when its drag exceeds the deadband (threshold * l =
  0.25 um) and points along the push (y component below -0.25 um for a
  downward push); waves are *independent* when every drag stays within the
  deadband.

The exact numbers asserted here were measured from the code when the claims
table was written: they are regression guards that keep ``docs/model.md``
true, not independent truth. The model's rules themselves are checked
against answers worked out by hand in ``tests/model/test_model_rules_against_hand_answers.py``.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math

import numpy as np
import pytest

from sim_core.files.assets import REFERENCE_ROD
from sim_core.files.scene import load_scene
from sim_core.model.push import PushRun
from sim_core.model.roles import ACTIVE, PASSIVE, classify
from sim_core.model.runner import SceneResult, run_scene
from sim_core.model.specs import PushSpec, Scene, StressSpec
from tests.builders import shipped_scene
from tests.conftest import SCENES, copy_state

READINGS = ("follow", "two-sided")
DEADBAND_UM = 0.05 * 5.0
"""The baseline deadband, threshold * rest length: the smallest motion the model itself resolves."""

FIG2_SCENES = (
    "fig2a",
    "fig2b-alpha-0.2",
    "fig2b-alpha-0.5",
    "fig2b-alpha-0.9",
    "fig2c-rest-5",
    "fig2c-rest-10",
    "fig2c-rest-15",
    "fig2d-threshold-10",
    "fig2d-threshold-20",
    "fig2d-threshold-30",
)


# ---- scenes and runs


def scene(name: str, reading: str) -> Scene:
    """A paper scene under ``reading`` (the shipped files name ``net``): every other parameter as
    the file gives it, but Fig. 2B's alpha 0.9 at 10 sub-steps under the readings that accept it."""
    return shipped_scene(name, reading)


@functools.cache
def run(name: str, reading: str) -> SceneResult:
    return run_scene(scene(name, reading), keep_frames=True)


def fig2a_travel(reading: str, travel_um: float) -> SceneResult:
    """Fig. 2A with the stress end moved straight up by ``travel_um`` (run to stationary)."""
    push = PushSpec(
        stress=(StressSpec(robot="robot", near_um=(150.0, 10.0), path_um=((150.0, 10.0 + travel_um),)),)
    )
    return run_scene(scene("fig2a", reading).with_pushes([push]))


def fig3c_with_c_end(reading: str, c_end_y: float) -> Scene:
    """Fig. 3C with point c pushed down to (149, c_end_y) instead of (149, 5)."""
    s = scene("fig3c", reading)
    pushes = list(s.pushes)
    c = pushes[2].stress[0]
    pushes[2] = PushSpec(stress=(StressSpec(robot=c.robot, index=c.index, path_um=((149.0, c_end_y),)),))
    return s.with_pushes(pushes)


# ---- measures


def arc_distance_um(result: SceneResult, push: int = 0) -> np.ndarray:
    """Per point, arc distance along the initial chain from the push's (single) stress point."""
    rest = np.nan_to_num(result.state.rest_um[:-1])
    cum = np.concatenate(([0.0], np.cumsum(rest)))
    return np.abs(cum - cum[result.pushes[push].stress[0]])


def largest_rise_um(disp: np.ndarray, stress: int) -> float:
    """Largest growth of displacement with distance from ``stress`` (see module docstring)."""
    worst = 0.0
    for side in (disp[stress::-1], disp[stress:]):
        nearest_min = np.minimum.accumulate(side)
        worst = max(worst, float((side[1:] - nearest_min[:-1]).max(initial=0.0)))
    return worst


def fit_r2(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Slope and R^2 of the least-squares line y = a x + b."""
    a, b = np.polyfit(x, y, 1)
    resid = y - (a * x + b)
    return float(a), float(1.0 - (resid @ resid) / ((y - y.mean()) @ (y - y.mean())))


def turning_angles(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Turning angle (rad) at every interior point and the mean length of its two springs (um)."""
    seg = np.diff(points, axis=0)
    length = np.hypot(seg[:, 0], seg[:, 1])
    heading = np.arctan2(seg[:, 1], seg[:, 0])
    turn = np.abs((np.diff(heading) + math.pi) % (2 * math.pi) - math.pi)
    return turn, (length[:-1] + length[1:]) / 2


def peak_curvature_per_um(points: np.ndarray) -> float:
    turn, mean_len = turning_angles(points)
    return float((turn / mean_len).max())


def largest_joint_angle_deg(points: np.ndarray) -> float:
    return float(np.degrees(turning_angles(points)[0].max()))


def active_count(result: SceneResult, push: int = 0) -> int:
    return int((result.pushes[push].roles == ACTIVE).sum())


def drags_um(s: Scene, push: int, points: tuple[int, ...]) -> list[np.ndarray]:
    """Drag vectors (um) of flat ``points`` by push ``push`` (see module docstring)."""
    state = s.initial_state()
    for spec in s.pushes[:push]:
        PushRun.from_spec(state, s.params, spec).run()
    held = copy_state(state)
    stress = s.pushes[push].stress[0]
    index = state.robot(stress.robot).start + stress.index
    zero = PushSpec(
        stress=(StressSpec(robot=stress.robot, index=stress.index, path_um=(tuple(held.positions[index]),)),)
    )
    PushRun.from_spec(held, s.params, zero).run()
    PushRun.from_spec(state, s.params, s.pushes[push]).run()
    return [state.positions[p] - held.positions[p] for p in points]


# ---- no point moves farther than the stress point


@pytest.mark.parametrize("reading", READINGS)
def test_no_point_ends_farther_than_stress_point(reading):
    """Holds in both readings, in every paper scene and every push."""
    for path in sorted(SCENES.glob("*.json")):
        for k, push in enumerate(run(path.stem, reading).pushes):
            disp = push.displacement_um
            assert disp.max() <= disp[list(push.stress)].max() + 1e-9, (path.stem, k)


@pytest.mark.parametrize("reading", READINGS)
@pytest.mark.parametrize("name", FIG2_SCENES)
def test_no_point_farther_than_stress_point_in_any_frame_fig2(reading, name):
    """The paper says "at any states" for Fig. 2A: every frame of every Fig. 2 scene."""
    push = run(name, reading).pushes[0]
    s = push.stress[0]
    for k, frame in enumerate(push.frames):
        d = frame - push.start
        disp = np.hypot(d[:, 0], d[:, 1])
        assert disp.max() <= disp[s] + 1e-9, k


# Documented exceptions in intermediate frames (docs/model.md): (scene, push) -> (step, excess um).
FRAME_EXCEPTIONS = {
    "follow": {("fig4b-K", 0): (10, 0.503)},
    "two-sided": {("fig3c", 2): (1, 0.154)},
}


@pytest.mark.parametrize("reading", READINGS)
def test_frames_where_a_point_runs_ahead_of_the_stress_point(reading):
    """Outside Fig. 2 a point can briefly lead the stress point: exactly these cases, by this much."""
    found = {}
    for path in sorted(SCENES.glob("*.json")):
        for k, push in enumerate(run(path.stem, reading).pushes):
            worst = (0.0, 0)
            for step, frame in enumerate(push.frames, start=1):
                d = frame - push.start
                disp = np.hypot(d[:, 0], d[:, 1])
                excess = float(disp.max() - disp[list(push.stress)].max())
                worst = max(worst, (excess, step))
            if worst[0] > 1e-9:
                found[(path.stem, k)] = (worst[1], round(worst[0], 3))
    assert found == FRAME_EXCEPTIONS[reading]


# ---- displacement falls with distance


def test_displacement_falls_with_distance_two_sided():
    """Holds: displacement never grows with distance from the stress point (Fig. 2A)."""
    result = run("fig2a", "two-sided")
    push = result.pushes[0]
    assert largest_rise_um(push.displacement_um, push.stress[0]) <= 1e-9


def test_displacement_falls_with_distance_follow_does_not_hold():
    """Does not hold: the follow chain's displacement dips then rises again by 1.23 um."""
    push = run("fig2a", "follow").pushes[0]
    rise = largest_rise_um(push.displacement_um, push.stress[0])
    assert rise > DEADBAND_UM
    assert rise == pytest.approx(1.23, abs=0.01)


def test_displacement_roughly_exponential_two_sided():
    """Holds by the stated criterion (R^2 0.964, decay 0.077/um), but a straight line fits better."""
    result = run("fig2a", "two-sided")
    active = result.pushes[0].roles == ACTIVE
    x = arc_distance_um(result)[active]
    disp = result.pushes[0].displacement_um[active]
    slope, r2 = fit_r2(x, np.log(disp))
    assert slope < 0 and r2 >= 0.95
    assert slope == pytest.approx(-0.0772, abs=0.0005)
    assert r2 == pytest.approx(0.964, abs=0.001)
    _, r2_line = fit_r2(x, disp)
    assert r2_line == pytest.approx(0.985, abs=0.001)


def test_displacement_roughly_exponential_follow_does_not_hold():
    """Does not hold: ln(displacement) vs arc distance over the active points gives R^2 = 0.42."""
    result = run("fig2a", "follow")
    active = result.pushes[0].roles == ACTIVE
    x = arc_distance_um(result)[active]
    _, r2 = fit_r2(x, np.log(result.pushes[0].displacement_um[active]))
    assert r2 < 0.95
    assert r2 == pytest.approx(0.423, abs=0.002)


# ---- Fig. 2A: growth with the stress point's travel

TRAVELS_UM = (10.0, 20.0, 30.0, 40.0, 50.0)


def _travel_series(reading):
    counts, passive_mean, passive_max = [], [], []
    for t in TRAVELS_UM:
        result = fig2a_travel(reading, t)
        push = result.pushes[0]
        assert push.stationary
        counts.append(active_count(result))
        passive = push.displacement_um[push.roles == PASSIVE]
        passive_mean.append(float(passive.mean()))
        passive_max.append(float(passive.max()))
    return counts, passive_mean, passive_max


def test_fig2a_active_points_and_passive_displacement_grow_with_travel_follow():
    """Holds: 3, 6, 9, 11, 14 active points; mean passive displacement 1.6 ... 32.7 um."""
    counts, passive_mean, _ = _travel_series("follow")
    assert all(b > a for a, b in itertools.pairwise(counts)), counts
    assert all(b > a for a, b in itertools.pairwise(passive_mean)), passive_mean
    assert counts == [3, 6, 9, 11, 14]
    assert (passive_mean[0], passive_mean[-1]) == pytest.approx((1.6, 32.7), abs=0.05)


def test_fig2a_growth_with_travel_two_sided_does_not_hold():
    """Does not hold: active points 3, 4, 5, 6, 6 (no growth 40 -> 50 um); passive points never move."""
    counts, _, passive_max = _travel_series("two-sided")
    assert counts == [3, 4, 5, 6, 6]
    assert max(passive_max) == 0.0


@pytest.mark.parametrize(
    ("reading", "documented"), [("follow", [3, 6, 9, 11, 14]), ("two-sided", [3, 4, 5, 6, 6])]
)
def test_fig2a_growth_within_one_push(reading, documented):
    """The paper's t1, t2, t3 are states of one push: the frames at 10, 20, ... 50 um of travel agree."""
    result = run("fig2a", reading)
    push = result.pushes[0]
    counts, passive_mean = [], []
    for travel in TRAVELS_UM:
        step = int(travel / scene("fig2a", reading).params.step_length_um)
        frame = push.frames[step - 1]
        assert np.hypot(*(frame[push.stress[0]] - push.start[push.stress[0]])) == pytest.approx(travel)
        roles, _ = classify(result.state, push.start, frame, push.stress, 0.05)
        d = frame - push.start
        counts.append(int((roles == ACTIVE).sum()))
        passive_mean.append(float(np.hypot(d[:, 0], d[:, 1])[roles == PASSIVE].mean()))
    assert counts == documented
    if reading == "follow":
        assert all(b > a for a, b in itertools.pairwise(passive_mean)), passive_mean
    else:
        assert max(passive_mean) == 0.0


# ---- Fig. 2A: passive points move together toward the stress point


def passive_drift(reading):
    """Fig. 2A's passive points at the end: count, smallest displacement (um) and the smallest
    component of displacement toward the stress point's final position (um)."""
    push = run("fig2a", reading).pushes[0]
    passive = np.flatnonzero(push.roles == PASSIVE)
    u = push.final[passive] - push.start[passive]
    toward = push.final[push.stress[0]] - push.start[passive]
    toward /= np.hypot(toward[:, 0], toward[:, 1])[:, None]
    along = (u * toward).sum(axis=1)
    return len(passive), float(push.displacement_um[passive].min()), float(along.min())


@pytest.mark.parametrize(
    ("reading", "documented"),
    [("follow", (13, 31.45, 28.88)), ("net", (4, 8.37, 7.88))],
)
def test_fig2a_passive_points_drift_together_toward_the_stress_point(reading, documented):
    """Holds under follow and net: every passive point moves by more than the deadband, toward the
    stress point (follow: 13 points, 31.5 .. 34.0 um, at least 28.9 um of it toward the stress point;
    net: 4 points, 8.4 .. 9.0 um, at least 7.9 um toward it)."""
    count, least, least_along = passive_drift(reading)
    assert least > DEADBAND_UM and least_along > DEADBAND_UM
    assert count == documented[0]
    assert least == pytest.approx(documented[1], abs=0.01)
    assert least_along == pytest.approx(documented[2], abs=0.01)


def test_fig2a_passive_points_drift_two_sided_does_not_hold():
    """Does not hold: the 21 passive points do not move at all."""
    count, least, _ = passive_drift("two-sided")
    assert count == 21
    push = run("fig2a", "two-sided").pushes[0]
    assert least == 0.0 and push.displacement_um[push.roles == PASSIVE].max() == 0.0


# ---- Fig. 2B: softer spring, more curvature

ALPHAS = (0.2, 0.5, 0.9)


def _peak_curvatures(prefix, values, reading, fmt="{}"):
    return [peak_curvature_per_um(run(prefix + fmt.format(v), reading).state.positions) for v in values]


def test_fig2b_softer_spring_more_curvature_follow_does_not_hold():
    """Does not hold: peak curvature 0.0433, 0.0453, 0.0437 /um for alpha 0.2, 0.5, 0.9 (not ordered)."""
    k = _peak_curvatures("fig2b-alpha-", ALPHAS, "follow")
    assert not k[0] > k[1] > k[2]
    assert k == pytest.approx([0.0433, 0.0453, 0.0437], abs=0.0001)


def test_fig2b_softer_spring_more_curvature_two_sided_does_not_hold():
    """Does not hold, reversed: peak curvature 0.127, 0.188, 0.237 /um rises with alpha (stiffer)."""
    k = _peak_curvatures("fig2b-alpha-", ALPHAS, "two-sided")
    assert k[0] < k[1] < k[2]
    assert k == pytest.approx([0.1274, 0.1882, 0.2373], abs=0.0001)


# ---- Fig. 2C: longer rest length, coarser and softer-looking

RESTS = (5, 10, 15)


def _joint_angles(reading):
    return [largest_joint_angle_deg(run(f"fig2c-rest-{r}", reading).state.positions) for r in RESTS]


def test_fig2c_longer_rest_length_coarser_follow():
    """Holds: fewer points, and the largest joint angle grows 13.4, 20.0, 26.1 degrees."""
    counts = [len(run(f"fig2c-rest-{r}", "follow").state.positions) for r in RESTS]
    assert counts == [29, 15, 11]
    a = _joint_angles("follow")
    assert a[0] < a[1] < a[2], a
    assert a == pytest.approx([13.4, 20.0, 26.1], abs=0.1)


def test_fig2c_longer_rest_length_coarser_two_sided_does_not_hold():
    """Fewer points, but the largest joint angle shrinks: 55.0, 39.8, 37.6 degrees."""
    a = _joint_angles("two-sided")
    assert a[0] > a[1] > a[2]
    assert a == pytest.approx([55.0, 39.8, 37.6], abs=0.1)


@pytest.mark.parametrize(
    ("reading", "documented"),
    [("follow", [0.0453, 0.0333, 0.0293]), ("two-sided", [0.1882, 0.0685, 0.0429])],
)
def test_fig2c_longer_rest_length_softer_looking_does_not_hold(reading, documented):
    """Softer-looking = more peak curvature (the paper's 2B sense); it falls with l in both readings."""
    k = _peak_curvatures("fig2c-rest-", RESTS, reading)
    assert k[0] > k[1] > k[2]
    assert k == pytest.approx(documented, abs=0.0001)


def test_fig2c_longer_rest_length_resembles_smaller_alpha_two_sided():
    """In two-sided both a longer l and a smaller alpha lengthen the bent part (active arc length, um)."""
    arc_l = [active_count(run(f"fig2c-rest-{r}", "two-sided")) * r for r in RESTS]
    arc_alpha = [active_count(run(f"fig2b-alpha-{a}", "two-sided")) * 5 for a in ALPHAS]
    assert arc_l == [30, 50, 60]
    assert arc_alpha == [60, 30, 15]


# ---- Fig. 2D: larger threshold, fewer active points

THRESHOLDS = (10, 20, 30)


def test_fig2d_larger_threshold_fewer_active_points_follow():
    """Holds: 12, 10, 9 active points."""
    counts = [active_count(run(f"fig2d-threshold-{t}", "follow")) for t in THRESHOLDS]
    assert counts[0] > counts[1] > counts[2], counts
    assert counts == [12, 10, 9]


def test_fig2d_larger_threshold_fewer_active_points_two_sided_does_not_hold():
    """Does not hold between 20 % and 30 %: 5, 4, 4 active points, and the two shapes coincide."""
    counts = [active_count(run(f"fig2d-threshold-{t}", "two-sided")) for t in THRESHOLDS]
    assert counts == [5, 4, 4]
    a = run("fig2d-threshold-20", "two-sided").state.positions
    b = run("fig2d-threshold-30", "two-sided").state.positions
    assert np.abs(a - b).max() < 1e-9


def _threshold_joint_angles(reading):
    return [largest_joint_angle_deg(run(f"fig2d-threshold-{t}", reading).state.positions) for t in THRESHOLDS]


@pytest.mark.parametrize(
    ("reading", "documented"),
    [("follow", [14.04, 14.60, 14.81]), ("net", [3.39, 5.21, 7.00])],
)
def test_fig2d_smaller_threshold_smoother(reading, documented):
    """Holds under follow (weakly: 5 %) and net: the largest joint angle (degrees) grows with the
    threshold 10, 20, 30 %, each time by more than 0.1 degree, so the smaller threshold gives the
    smoother shape."""
    a = _threshold_joint_angles(reading)
    assert a[1] - a[0] > 0.1 and a[2] - a[1] > 0.1
    assert a == pytest.approx(documented, abs=0.01)


def test_fig2d_smaller_threshold_smoother_two_sided_does_not_hold():
    """Does not hold: 59.0, 63.4, 63.4 degrees (the 20 % and 30 % shapes are identical)."""
    a = _threshold_joint_angles("two-sided")
    assert abs(a[2] - a[1]) < 1e-6
    assert a == pytest.approx([59.04, 63.43, 63.43], abs=0.01)


# ---- Fig. 3: waves

A3B, B3B, C3B = 39, 15, 27  # flat indices of a (209, 15), b (89, 15), c (149, 15)
A3C, B3C, C3C = 33, 21, 27  # a (179, 15), b (119, 15), c (149, 15)


def _wave_drags_3b(reading):
    s = scene("fig3b", reading)
    a_by_b = drags_um(s, 1, (A3B,))[0]
    a_by_c, b_by_c = drags_um(s, 2, (A3B, B3B))
    return [float(np.hypot(*v)) for v in (a_by_b, a_by_c, b_by_c)]


def test_fig3b_waves_independent_two_sided():
    """Holds: no push drags an earlier peak by more than the deadband."""
    assert max(_wave_drags_3b("two-sided")) <= DEADBAND_UM


def test_fig3b_waves_independent_follow_does_not_hold():
    """Does not hold: b drags a by 2.6 um, c drags a by 2.7 um and b by 4.4 um."""
    drags = _wave_drags_3b("follow")
    assert min(drags) > DEADBAND_UM
    assert drags == pytest.approx([2.62, 2.69, 4.35], abs=0.01)


@pytest.mark.parametrize("c_end_y", [5.0, 2.7], ids=["scene-c-to-5", "paper-c-to-2.7"])
def test_fig3c_push_at_c_drags_peaks_follow(c_end_y):
    """Holds: c's push drags both peaks by more than the deadband, downward with c."""
    a, b = drags_um(fig3c_with_c_end("follow", c_end_y), 2, (A3C, B3C))
    for v in (a, b):
        assert np.hypot(*v) > DEADBAND_UM and v[1] < -DEADBAND_UM, v


@pytest.mark.parametrize("c_end_y", [5.0, 2.7], ids=["scene-c-to-5", "paper-c-to-2.7"])
def test_fig3c_push_at_c_drags_peaks_two_sided_does_not_hold(c_end_y):
    """Does not hold: the drags of a and b by c stay below 0.01 um (the peaks move only by relaxing)."""
    a, b = drags_um(fig3c_with_c_end("two-sided", c_end_y), 2, (A3C, B3C))
    assert max(np.hypot(*a), np.hypot(*b)) < 0.01


@pytest.mark.parametrize("reading", READINGS)
def test_fig3c_c_ends_on_its_path_not_at_the_papers_point(reading):
    """A stress point ends at its last waypoint: c at (149, 5), 2.3 um above the paper's (149, 2.7)."""
    result = run("fig3c", reading)
    assert tuple(result.state.positions[C3C]) == (149.0, 5.0)
    variant = run_scene(fig3c_with_c_end(reading, 2.7))
    assert tuple(variant.state.positions[C3C]) == (149.0, 2.7)


# ---- Fig. 4B letter U: two stress points


def test_fig4b_u_follow_return_sweep_keeps_the_robot_whole():
    """Under follow the chain between the two stress points' regions is swept back from the
    boundary (docs/model.md, section 3), so the U ends within the deadband: no spring longer than
    5.25 um (rest 5 um). Two-sided settles at a fixed point with its longest spring at 12.98 um."""
    follow = run("fig4b-U", "follow")
    assert follow.pushes[0].reason == "within_threshold"
    assert float(np.nanmax(follow.state.spring_lengths())) <= 5.25
    two = run("fig4b-U", "two-sided").state.spring_lengths()
    assert float(np.nanmax(two)) == pytest.approx(12.98, abs=0.01)


# ---- Fig. 4B letters P and K (documented shapes, see docs/model.md)


def test_fig4b_letter_p_documented():
    """follow: a loop whose stem is dragged up (its foot from (0, 0) to (0.07, 106.9));
    two-sided: the foot stays, the chain is a stretched straight line (longest spring 25.1 um)."""
    follow = run("fig4b-P", "follow")
    assert follow.pushes[0].reason == "within_threshold"
    assert follow.state.positions[0] == pytest.approx([0.07, 106.93], abs=0.01)
    two = run("fig4b-P", "two-sided")
    assert tuple(two.state.positions[0]) == (0.0, 0.0)
    assert float(np.nanmax(two.state.spring_lengths())) == pytest.approx(25.09, abs=0.01)


def test_fig4b_letter_k_documented():
    """follow: the whole right robot is drawn toward the left one (its ends at x = 75.7);
    two-sided: its ends stay at (90, 5) and (90, 154), giving a K (longest spring 37.0 um)."""
    for reading, ends in (("follow", [[75.72, 86.07], [75.72, 100.97]]), ("two-sided", [[90, 5], [90, 154]])):
        result = run("fig4b-K", reading)
        right = result.state.points("right")
        assert np.abs(np.array([right[0], right[-1]]) - ends).max() < 0.01, reading
        left = result.state.robot("left")
        assert np.array_equal(result.state.points("left"), result.initial[left.start : left.stop])
    two = run("fig4b-K", "two-sided")
    assert float(np.nanmax(two.state.spring_lengths())) == pytest.approx(36.98, abs=0.01)


def test_follow_pin_holds_the_chain_back():
    """Under follow a pin anchors a return sweep, so pinning the P's foot keeps the foot at (0, 0)
    and every spring within the deadband (longest 5.24 um, rest 5 um); two-sided also holds the
    foot but ends at a fixed point with springs stretched up to 25.1 um."""
    base = load_scene(SCENES / "fig4b-P.json")
    pinned = dataclasses.replace(base, robots=(dataclasses.replace(base.robots[0], pinned=(0,)),))
    longest = {}
    reasons = {}
    for reading in READINGS:
        result = run_scene(pinned.with_params(pinned.params.with_changes(reading=reading)))
        assert tuple(result.state.positions[0]) == (0.0, 0.0)
        longest[reading] = float(np.nanmax(result.state.spring_lengths()))
        reasons[reading] = result.pushes[0].reason
    assert reasons == {"follow": "within_threshold", "two-sided": "fixed_point"}
    assert longest["follow"] <= 5.25
    assert longest["two-sided"] == pytest.approx(25.09, abs=0.01)


# ---- the rod reference (mechanics): the same claims, scenes and measures
#
# The rod of assets/rods/reference.json (EI = 1000 nN um^2, mu q = 1 nN/um: a bending
# length (EI / (mu q))^(1/3) of 10 um, as in ../shared/notes/model-reading.md) replaces the
# spring chain; the scenes' other parameters are unchanged (alpha does not enter the rod,
# the threshold only the role classification).

ROD_FILE = REFERENCE_ROD


def rod_block(**changes: float) -> dict:
    import json

    return {**json.loads(ROD_FILE.read_text()), **changes}


def rod_scene(name: str, **changes: float) -> Scene:
    from sim_core.rod.params import rod_from_dict

    return load_scene(SCENES / f"{name}.json").with_rod(rod_from_dict(rod_block(**changes)))


@functools.cache
def rod_run(name: str) -> SceneResult:
    return run_scene(rod_scene(name), keep_frames=True)


def start_push(s: Scene, state, spec: PushSpec):
    """A push run under the scene's reading (the rod's natural shape: the scene's start)."""
    if s.params.reading == "rod":
        from sim_core.rod.push import RodPushRun
        from sim_core.rod.solver import RodModel

        return RodPushRun.from_spec(state, s.params, RodModel(s.initial_state(), s.rod), spec)
    return PushRun.from_spec(state, s.params, spec)


def rod_drags_um(s: Scene, push: int, points: tuple[int, ...]) -> list[np.ndarray]:
    """:func:`drags_um` under the rod."""
    state = s.initial_state()
    for spec in s.pushes[:push]:
        start_push(s, state, spec).run()
    held = copy_state(state)
    stress = s.pushes[push].stress[0]
    index = state.robot(stress.robot).start + stress.index
    zero = PushSpec(
        stress=(StressSpec(robot=stress.robot, index=stress.index, path_um=(tuple(held.positions[index]),)),)
    )
    start_push(s, held, zero).run()
    start_push(s, state, s.pushes[push]).run()
    return [state.positions[p] - held.positions[p] for p in points]


@pytest.mark.slow  # the rod solved on the paper's scenes
def test_rod_no_point_farther_than_the_stress_point():
    """Holds at the end of every push of every scene and in every frame except fig4b-K's,
    where a point leads the turning stress point by 2.0 um (under follow, 0.50 um)."""
    found = {}
    for path in sorted(SCENES.glob("*.json")):
        for k, push in enumerate(rod_run(path.stem).pushes):
            assert push.reason == "equilibrium"
            disp = push.displacement_um
            assert disp.max() <= disp[list(push.stress)].max() + 1e-9, (path.stem, k)
            worst = 0.0
            for frame in push.frames:
                d = np.hypot(*(frame - push.start).T)
                worst = max(worst, float(d.max() - d[list(push.stress)].max()))
            if worst > 1e-9:
                found[(path.stem, k)] = round(worst, 2)
    # K's path turns sharply and the rod snaps within one step there: how far the point
    # leads depends on how that step is solved (0.41 um when it was split in half steps,
    # 2.01 um in one), so only the scene and a bound are asserted.
    assert set(found) == {("fig4b-K", 0)} and found[("fig4b-K", 0)] < 2.5


def test_rod_displacement_falls_with_distance_but_not_exponentially():
    """Monotone within the deadband (largest rise 0.002 um); ln(displacement) against arc
    distance over the active points gives R^2 = 0.915 (< 0.95: not roughly exponential)."""
    result = rod_run("fig2a")
    push = result.pushes[0]
    assert largest_rise_um(push.displacement_um, push.stress[0]) < 0.01
    active = push.roles == ACTIVE
    slope, r2 = fit_r2(arc_distance_um(result)[active], np.log(push.displacement_um[active]))
    assert slope < 0 and r2 < 0.95
    assert r2 == pytest.approx(0.915, abs=0.005)


@pytest.mark.slow  # the rod solved on the paper's scenes
def test_rod_fig2a_active_points_and_passive_displacement_grow_with_travel():
    """Holds: 8, 13, 17, 20, 23 active points for 10..50 um; mean passive displacement
    1.3, 3.6, 6.7, 10.4, 14.6 um (the tail slides toward the stress point)."""
    counts, passive = [], []
    for t in TRAVELS_UM:
        stress = StressSpec(robot="robot", near_um=(150.0, 10.0), path_um=((150.0, 10.0 + t),))
        result = run_scene(rod_scene("fig2a").with_pushes([PushSpec(stress=(stress,))]))
        counts.append(active_count(result))
        p = result.pushes[0]
        passive.append(float(p.displacement_um[p.roles == PASSIVE].mean()))
    assert counts == [8, 13, 17, 20, 23]
    assert all(b > a for a, b in itertools.pairwise(passive))
    assert passive == pytest.approx([1.27, 3.65, 6.74, 10.42, 14.63], abs=0.01)


@pytest.mark.slow  # the rod solved on the paper's scenes
def test_rod_fig2b_softer_rod_more_curvature_does_not_hold():
    """Does not hold: with EI scaled like alpha (400, 1000, 1800 nN um^2: bending lengths
    7.4, 10, 12.2 um) peak curvature is 0.00789, 0.00788, 0.00785 /um, flat within 0.5 %:
    the bent region is longer than the bending length, so friction, not EI, sets the shape."""
    scenes = [rod_scene(f"fig2b-alpha-{a}", bending_stiffness_nN_um2=2000 * a) for a in ALPHAS]
    k = [peak_curvature_per_um(run_scene(s).state.positions) for s in scenes]
    assert max(k) / min(k) < 1.01
    assert k == pytest.approx([0.00789, 0.00788, 0.00785], abs=0.00001)


def test_rod_fig2c_coarser_only_by_sampling_and_not_softer():
    """The same rod sampled at l = 5, 10, 15 um: largest joint angle 2.3, 4.5, 6.7 degrees
    (coarser: it grows with l, the turning spread over fewer joints) while peak curvature
    stays 0.0079 /um (not softer-looking)."""
    angles = [largest_joint_angle_deg(rod_run(f"fig2c-rest-{r}").state.positions) for r in RESTS]
    assert angles == pytest.approx([2.26, 4.51, 6.73], abs=0.01)
    k = [peak_curvature_per_um(rod_run(f"fig2c-rest-{r}").state.positions) for r in RESTS]
    assert max(k) / min(k) < 1.01


def test_rod_fig2d_fewer_active_points_only_through_the_classification():
    """21, 17, 15 active points for thresholds 10, 20, 30 %, but the three shapes are
    identical: the threshold does not enter the rod, only which relative motion counts."""
    counts = [active_count(rod_run(f"fig2d-threshold-{t}")) for t in THRESHOLDS]
    assert counts == [21, 17, 15]
    a = rod_run("fig2d-threshold-10").state.positions
    for t in (20, 30):
        assert np.array_equal(a, rod_run(f"fig2d-threshold-{t}").state.positions)


@pytest.mark.slow  # the rod solved on the paper's scenes
def test_rod_fig3b_waves_independent_does_not_hold():
    """Does not hold: b's push drags a by 3.6 um, c's drags a by 1.4 um and b by 4.7 um: an
    inextensible rod draws the length of a new bump from its neighbours."""
    s = rod_scene("fig3b")
    drags = [float(np.hypot(*v)) for v in rod_drags_um(s, 1, (A3B,)) + rod_drags_um(s, 2, (A3B, B3B))]
    assert min(drags) > DEADBAND_UM
    # Within 0.05 um: how Newton is led through the stick-slip transitions moves these by
    # about 0.02 um (the regularised friction lets the path through them matter slightly).
    assert drags == pytest.approx([3.60, 1.36, 4.66], abs=0.05)


@pytest.mark.slow  # the rod solved on the paper's scenes
@pytest.mark.parametrize("c_end_y", [5.0, 2.7], ids=["scene-c-to-5", "paper-c-to-2.7"])
def test_rod_fig3c_push_at_c_drags_peaks(c_end_y):
    """Holds: c's push drags a by 8.0 um and b by 10.5 um downward (9.5, 12.0 to 2.7)."""
    s = rod_scene("fig3c")
    pushes = list(s.pushes)
    c = pushes[2].stress[0]
    pushes[2] = PushSpec(stress=(StressSpec(robot=c.robot, index=c.index, path_um=((149.0, c_end_y),)),))
    a, b = rod_drags_um(s.with_pushes(pushes), 2, (A3C, B3C))
    for v in (a, b):
        assert np.hypot(*v) > DEADBAND_UM and v[1] < -DEADBAND_UM, v
    expected = {5.0: [8.02, 10.48], 2.7: [9.53, 12.04]}[c_end_y]
    assert [float(np.hypot(*a)), float(np.hypot(*b))] == pytest.approx(expected, abs=0.05)


@pytest.mark.slow  # the rod solved on the paper's scenes
def test_rod_fig4b_letters():
    """P: the foot stays (moves 0.004 um) and the path makes a small closed bowl; U: whole,
    every spring within 1e-5 of its length; K: the right robot is dragged as a whole toward
    the left one (its ends from x = 90 to 67.4 and 68.1 um, within 0.3 um: it snaps where
    the path turns, see above), as under follow."""
    p = rod_run("fig4b-P")
    assert np.hypot(*p.state.positions[0]) < 0.01
    pts = p.state.positions
    bowl = pts[pts[:, 1] > 70]
    assert 10.0 < float(np.ptp(bowl[:, 0])) < 20.0
    u = rod_run("fig4b-U")
    lengths = u.state.spring_lengths()
    assert np.nanmax(np.abs(lengths - u.state.rest_um) / u.state.rest_um) < 1e-4
    right = rod_run("fig4b-K").state.points("right")
    assert [float(right[0, 0]), float(right[-1, 0])] == pytest.approx([67.4, 68.1], abs=0.3)


def test_rod_fig2b_holds_once_the_bending_length_reaches_the_bent_region():
    """With EI 100 times larger (bending lengths 34, 46, 57 um, as long as the bent part of
    Fig. 2B), peak curvature 0.0069, 0.0053, 0.0039 /um: the softer rod bends more sharply,
    the paper's direction (the reading notes report the same from about 46 um)."""
    scenes = [rod_scene(f"fig2b-alpha-{a}", bending_stiffness_nN_um2=2e5 * a) for a in ALPHAS]
    k = [peak_curvature_per_um(run_scene(s).state.positions) for s in scenes]
    assert k[0] > k[1] > k[2]
    assert k == pytest.approx([0.00692, 0.00534, 0.00386], abs=0.00002)

# ---- the net reading (sim_core/model/readings/net.py): every claim, measured
#
# fig2b-alpha-0.9 cannot run under net (alpha > 0.5 is refused); 2B uses alpha 0.2 and 0.5, and
# 20 sub-steps at 0.45 for the 0.9 scene's "N at alpha = 2N at alpha / 2" stand-in.

NET_SCENES = tuple(p.stem for p in sorted(SCENES.glob("*.json")) if p.stem != "fig2b-alpha-0.9")


def test_net_refuses_the_alpha_09_scene():
    paper = scene("fig2b-alpha-0.9", "follow")  # the paper's alpha 0.9
    assert paper.params.alpha == 0.9
    with pytest.raises(ValueError, match="under reading net"):
        paper.params.with_changes(reading="net")
    shipped = scene("fig2b-alpha-0.9", "net")  # what the file ships: the stand-in
    assert (shipped.params.alpha, shipped.params.substeps) == (0.45, 20)


def test_net_no_point_farther_than_stress_point_at_any_end_or_frame():
    """Holds: at the end of every push of every scene and in every frame (no exceptions at all)."""
    for name in NET_SCENES:
        for k, push in enumerate(run(name, "net").pushes):
            s = list(push.stress)
            for frame in [*push.frames, push.final]:
                d = frame - push.start
                disp = np.hypot(d[:, 0], d[:, 1])
                assert disp.max() <= disp[s].max() + 1e-9, (name, k)


def test_net_displacement_falls_with_distance():
    """Holds: largest rise 0 (fig2a)."""
    push = run("fig2a", "net").pushes[0]
    assert largest_rise_um(push.displacement_um, push.stress[0]) <= 1e-9


def test_net_displacement_roughly_exponential():
    """Holds: R^2 0.963 over the 23 active points, decay 0.0156 /um; a straight line fits worse (0.879)."""
    result = run("fig2a", "net")
    active = result.pushes[0].roles == ACTIVE
    x = arc_distance_um(result)[active]
    disp = result.pushes[0].displacement_um[active]
    slope, r2 = fit_r2(x, np.log(disp))
    assert slope < 0 and r2 >= 0.95
    assert int(active.sum()) == 23
    assert (slope, r2) == pytest.approx((-0.0156, 0.9625), abs=0.0005)
    assert fit_r2(x, disp)[1] == pytest.approx(0.879, abs=0.001)


def test_net_growth_with_travel_holds_between_stationary_ends():
    """Holds for pushes of 10..50 um run to stationary: 5, 10, 15, 20, 23 active points; mean passive
    displacement 0.13, 0.96, 2.90, 5.54, 8.70 um (the passive points drift together)."""
    counts, passive_mean, _ = _travel_series("net")
    assert counts == [5, 10, 15, 20, 23]
    assert all(b > a for a, b in itertools.pairwise(passive_mean)), passive_mean
    assert passive_mean[-1] == pytest.approx(8.70, abs=0.01)


def test_net_growth_within_one_push_does_not_hold():
    """Does not hold in the frames of the one 50 um push (the chain is still relaxing there):
    8, 12, 12, 20, 18 active points at 10 ... 50 um of travel."""
    result = run("fig2a", "net")
    push = result.pushes[0]
    counts = []
    for travel in TRAVELS_UM:
        frame = push.frames[int(travel / 2.5) - 1]
        roles, _ = classify(result.state, push.start, frame, push.stress, 0.05)
        counts.append(int((roles == ACTIVE).sum()))
    assert counts == [8, 12, 12, 20, 18]


def test_net_fig2b_softer_spring_more_curvature_does_not_hold():
    """Does not hold, flat: peak curvature 0.00888, 0.00909 /um for alpha 0.2, 0.5 (and 0.9 is refused;
    its stand-in, 20 sub-steps at 0.45, gives the same 0.009 /um): no force is left in a chain within
    the deadband, so alpha only shapes the path the relaxation took."""
    k = _peak_curvatures("fig2b-alpha-", (0.2, 0.5), "net")
    assert k == pytest.approx([0.00888, 0.00909], abs=0.00002)
    stand_in = scene("fig2b-alpha-0.5", "net")
    stand_in = stand_in.with_params(stand_in.params.with_changes(alpha=0.45, substeps=20))
    k09 = peak_curvature_per_um(run_scene(stand_in).state.positions)
    assert abs(k09 - k[1]) / k[1] < 0.15
    assert not k[0] > k[1]


def test_net_fig2c_longer_rest_length_coarser():
    """Holds: 29, 15, 11 points; largest joint angle 2.7, 5.7, 8.6 degrees."""
    assert [len(run(f"fig2c-rest-{r}", "net").state.positions) for r in RESTS] == [29, 15, 11]
    assert _joint_angles("net") == pytest.approx([2.72, 5.70, 8.63], abs=0.01)


def test_net_fig2c_longer_rest_length_softer_looking():
    """Holds, weakly: peak curvature 0.00909, 0.00956, 0.00970 /um rises with l (7 % over l = 5 .. 15)."""
    k = _peak_curvatures("fig2c-rest-", RESTS, "net")
    assert k[0] < k[1] < k[2]
    assert k == pytest.approx([0.00909, 0.00956, 0.00970], abs=0.00002)


def test_net_fig2d_larger_threshold_fewer_active_points():
    """Holds: 19, 14, 11 active points."""
    assert [active_count(run(f"fig2d-threshold-{t}", "net")) for t in THRESHOLDS] == [19, 14, 11]


def test_net_fig3b_waves_independent_does_not_hold():
    """Does not hold: b's push leaves a alone (0.00 um), but c's push drags a and b by 1.50 um each."""
    drags = _wave_drags_3b("net")
    assert drags == pytest.approx([0.0, 1.497, 1.497], abs=0.002)
    assert max(drags) > DEADBAND_UM


@pytest.mark.parametrize(
    ("c_end_y", "documented"),
    [(5.0, (3.84, 5.93)), (2.7, (5.54, 7.67))],
    ids=["scene-c-to-5", "paper-c-to-2.7"],
)
def test_net_fig3c_push_at_c_drags_peaks(c_end_y, documented):
    """Holds: c's push drags a and b downward by 3.8 and 5.9 um (5.5 and 7.7 um with c to 2.7)."""
    a, b = drags_um(fig3c_with_c_end("net", c_end_y), 2, (A3C, B3C))
    for v in (a, b):
        assert np.hypot(*v) > DEADBAND_UM and v[1] < -DEADBAND_UM, v
    assert (np.hypot(*a), np.hypot(*b)) == pytest.approx(documented, abs=0.01)


def test_net_fig3c_c_ends_on_its_path():
    assert tuple(run("fig3c", "net").state.positions[C3C]) == (149.0, 5.0)


def test_net_letters_u_p_k_documented():
    """U: within the deadband (longest spring 5.25 um), no return sweep needed. P: the foot stays at
    (0, 0) and the bowl spans x = 0 .. 17.8 um (the target's is 40 um). K: the right robot's ends are
    drawn to (66.4, 54.3) and (71.2, 125.7); the left robot does not move."""
    u = run("fig4b-U", "net")
    assert u.pushes[0].reason == "within_threshold"
    assert float(np.nanmax(u.state.spring_lengths())) <= 5.25
    p = run("fig4b-P", "net")
    assert p.pushes[0].reason == "within_threshold"
    assert tuple(p.state.positions[0]) == (0.0, 0.0)
    assert float(p.state.positions[:, 0].max()) == pytest.approx(17.77, abs=0.01)
    k = run("fig4b-K", "net")
    right = k.state.points("right")
    assert np.abs(np.array([right[0], right[-1]]) - [[66.36, 54.32], [71.23, 125.66]]).max() < 0.01
    left = k.state.robot("left")
    assert np.array_equal(k.state.points("left"), k.initial[left.start : left.stop])


def test_net_pin_holds_the_chain_back():
    """Under net a pin pulls like any neighbour: the P with its foot pinned keeps the foot at (0, 0)
    and ends within the deadband (longest spring 5.25 um, rest 5 um)."""
    base = load_scene(SCENES / "fig4b-P.json")
    pinned = dataclasses.replace(base, robots=(dataclasses.replace(base.robots[0], pinned=(0,)),))
    result = run_scene(pinned.with_params(pinned.params.with_changes(reading="net")))
    assert tuple(result.state.positions[0]) == (0.0, 0.0)
    assert result.pushes[0].reason == "within_threshold"
    assert float(np.nanmax(result.state.spring_lengths())) <= 5.25


def test_rod_fig2a_passive_points_drift_together_toward_the_stress_point():
    """Holds: the 4 passive points move 14.63 um (together, within 0.003 um), at least 13.7 um of
    it toward the stress point: the tail slides after the bend."""
    push = rod_run("fig2a").pushes[0]
    passive = np.flatnonzero(push.roles == PASSIVE)
    u = push.final[passive] - push.start[passive]
    toward = push.final[push.stress[0]] - push.start[passive]
    toward /= np.hypot(toward[:, 0], toward[:, 1])[:, None]
    disp = push.displacement_um[passive]
    assert len(passive) == 4
    assert disp.min() == pytest.approx(14.63, abs=0.01) and disp.max() - disp.min() < 0.003
    assert float((u * toward).sum(axis=1).min()) == pytest.approx(13.67, abs=0.01)


@pytest.mark.slow  # the rod solved on the paper's scenes
def test_rod_fig2d_smaller_threshold_smoother_does_not_hold():
    """Does not hold: the threshold does not enter the rod, so the largest joint angle is the
    same 2.26 degrees for 10, 20 and 30 %."""
    a = [largest_joint_angle_deg(rod_run(f"fig2d-threshold-{t}").state.positions) for t in THRESHOLDS]
    assert a == pytest.approx([2.26] * 3, abs=0.005) and max(a) == min(a)
