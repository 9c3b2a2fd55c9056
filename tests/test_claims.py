"""The paper's qualitative claims, checked on its own scenarios under both readings.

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
against answers worked out by hand in ``tests/test_hand_answers.py``.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math

import numpy as np
import pytest

from sim_core import PushRun, PushSpec, Scene, SceneResult, StressSpec, load_scene, run_scene
from sim_core.roles import ACTIVE, PASSIVE, classify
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
    """A paper scene under ``reading`` (every other parameter as the file gives it)."""
    s = load_scene(SCENES / f"{name}.json")
    return s.with_params(s.params.with_changes(reading=reading))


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
