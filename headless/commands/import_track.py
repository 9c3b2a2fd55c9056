"""``python main.py import-track TRACK.csv --scene SCENE.json --out NEW.json``.

Turns a tracked stress point (a particle tracker's CSV export) into a push
appended to a scene. See :data:`TIMING_HELP` for how measured time maps to
the model's time steps.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from headless.cli.skeleton import begin, describe
from sim_core import InputError
from sim_core.files import Track
from sim_core.model import ChainState, ModelParams

TIMING_HELP = """\
how time maps to the model:
  The model moves a stress point along its path by at most speed_um_per_s * dt_s
  per time step (scene file, model section). The push always keeps the track's
  geometry: every tracked position is a waypoint, in order, starting with the
  first one. The stress point is the robot point nearest the first tracked
  position when the push starts (after the scene's earlier pushes), among the
  free points of --robot (default: of every robot).

  --timing measured (default): each waypoint also gets the time step at which
  it was measured, path_steps = floor((time_s - first time_s) / dt_s), and the
  push is released at the last one. The stress point never runs ahead of the
  measurement, so the replay follows the measured timing, quantised to dt_s.
  Where the tracked point moved faster than speed_um_per_s the model's point
  lags behind and catches up after (the command reports by how much).

  --timing geometry: no times are kept; the stress point runs along the
  tracked path at the model's constant speed_um_per_s (like a scene's
  hand-written pushes).

CSV: a header row with columns time_s, x_um, y_um (any order, other columns
ignored), at least two data rows, finite numbers, time strictly increasing.
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The import-track command's options."""
    describe(parser, TIMING_HELP)
    parser.add_argument("track", metavar="TRACK.csv", help="tracked stress point: time_s,x_um,y_um")
    parser.add_argument("--scene", required=True, metavar="SCENE.json", help="scene to append the push to")
    parser.add_argument("--out", required=True, metavar="NEW.json", help="scene file to write (atomic)")
    parser.add_argument(
        "--robot", metavar="NAME", help="robot the tracked point belongs to (default: nearest)"
    )
    parser.add_argument(
        "--timing",
        choices=("measured", "geometry"),
        default="measured",
        help="keep the measured timing (default) or only the path geometry; see below",
    )
    parser.add_argument("--label", help="the push's label (default: 'tracked: TRACK.csv')")


def path_steps_for(time_s: tuple[float, ...], dt_s: float) -> tuple[int, ...]:
    """Per tracked row, the time steps taken when it was measured: floor((t - t0) / dt).

    A tiny tolerance keeps ``0.3 / 0.1 = 2.9999999999999996`` at step 3.
    """
    t = np.asarray(time_s, dtype=np.float64)
    with np.errstate(over="ignore", invalid="ignore"):
        steps = np.floor((t - t[0]) / dt_s + 1e-9)
    if not (np.isfinite(steps[-1]) and steps[-1] <= MAX_TRACK_STEPS):
        raise InputError(
            "command line",
            "--timing measured",
            f"the track lasts {t[-1] - t[0]:g} s, {steps[-1]:.3g} time steps of the scene's "
            f"model.dt_s = {dt_s:g} s; expected at most {MAX_TRACK_STEPS:.0e} steps "
            "(a larger dt_s, or --timing geometry)",
        )
    return tuple(int(v) for v in steps.tolist())


MAX_TRACK_STEPS = 100_000_000
"""The most time steps a measured track may span (the largest model.max_steps)."""


def nearest_point(
    state: ChainState, pinned: np.ndarray, robots: list[str], xy: tuple[float, float]
) -> tuple[str, int, float]:
    """The free point nearest ``xy`` (um) among ``robots``: (robot, index, distance um).

    Ties go to the earlier robot and lower index.
    """
    best: tuple[str, int, float] | None = None
    for name in robots:
        r = state.robot(name)
        d = state.positions[r.start : r.stop] - np.asarray(xy, dtype=np.float64)
        dist = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])
        dist[pinned[r.start : r.stop]] = np.inf
        i = int(np.argmin(dist))
        if math.isfinite(dist[i]) and (best is None or dist[i] < best[2]):
            best = (name, i, float(dist[i]))
    if best is None:
        raise InputError(
            "command line", "--robot", "every point of the robot(s) is pinned; no free point to push"
        )
    return best


def catch_up_step(
    start: np.ndarray, track: Track, steps: tuple[int, ...] | None, step_um: float, max_steps: int
) -> int | None:
    """The time step at which the model's stress point reaches the last tracked position,
    or None if that is beyond ``max_steps`` (the push would stop at the step limit).

    Worked out in closed form, in time linear in the rows (a step-by-step walk costs
    rows x steps). The point advances ``step_um`` per step but never past the waypoints
    known so far (:class:`sim_core.model.path.StressPath`): waypoints known after step ``u``
    form a plateau of reachable arc length ``c`` from step ``u + 1`` on. The point is at
    the end ``L`` at step ``n`` when ``n >= L / step_um``, every plateau ``c < L`` that
    ended at step ``b`` satisfies ``n >= b + (L - c) / step_um``, and the last waypoint
    is known (``n > u_last``). Rounding of the running sum can move it by one step.
    """
    xy = np.vstack(
        (np.asarray(start, dtype=np.float64).reshape(1, 2), np.asarray(track.xy_um, dtype=np.float64))
    )
    seg = np.diff(xy, axis=0)
    cum = np.concatenate(([0.0], np.cumsum(np.sqrt(seg[:, 0] * seg[:, 0] + seg[:, 1] * seg[:, 1]))))
    known = np.concatenate(([0], np.asarray(steps if steps else [0] * len(track.xy_um), dtype=np.int64)))
    total = float(cum[-1])
    # One plateau per distinct known-after step: its reach is the cum of its group's last waypoint.
    last_of_group = np.flatnonzero(np.diff(known, append=known[-1] + 1))
    starts = known[last_of_group]  # plateau i is usable from step starts[i] + 1 ...
    ends = np.append(starts[1:], np.iinfo(np.int64).max)  # ... to step ends[i]
    reach = cum[last_of_group]
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        need = [1.0, float(known[-1] + 1), math.ceil(total / step_um) if total > 0 else 0.0]
        short = reach < total
        if short.any():
            need.append(float(np.max(ends[short] + np.ceil((total - reach[short]) / step_um))))
    n = max(need)
    if not math.isfinite(n) or n > max_steps:
        return None
    return int(n)


def run(args: argparse.Namespace) -> int:
    """Append the tracked push to the scene and write the new scene; return the exit status."""
    from sim_core.files import (
        check_out_file,
        load_scene,
        read_track,
        resolve_scene_path,
        save_scene,
        scene_from_dict,
    )
    from sim_core.model import PushSpec, StressSpec, run_scene

    begin(args, out_what="a scene file path")
    check_out_file(args.out)  # a link, FIFO, device or folder there is refused before any work
    args.scene = str(resolve_scene_path(args.scene, "--scene"))  # a shipped scene by name
    scene = load_scene(args.scene, args.max_input_mb)
    track = read_track(args.track, args.max_input_mb)
    names = [r.name for r in scene.robots]
    if args.robot is not None and args.robot not in names:
        raise InputError(
            "command line",
            "--robot",
            f"expected a robot of {args.scene} ({', '.join(names)}), got {args.robot!r}",
        )
    from sim_core.studies import check_budget

    check_budget([scene], args.scene, args.max_work)  # the earlier pushes run first
    # The point is chosen where the robot is when this push starts: after the earlier pushes.
    before = run_scene(scene)
    state = before.state
    robot, index, dist = nearest_point(
        state, state.pinned, [args.robot] if args.robot else names, track.xy_um[0]
    )
    params = scene.params
    steps = path_steps_for(track.time_s, params.dt_s) if args.timing == "measured" else None
    stress = StressSpec(robot=robot, path_um=track.xy_um, index=index, path_steps=steps)
    label = args.label if args.label is not None else f"tracked: {Path(args.track).name}"
    push = PushSpec(stress=(stress,), release_step=steps[-1] if steps else 0, label=label)
    new = scene.with_pushes((*scene.pushes, push))
    new = scene_from_dict(new.to_dict(), args.out)  # the file we write must load back
    try:
        save_scene(new, args.out)
    except OSError as err:
        raise InputError(args.out, "--out", f"cannot write the scene: {err.strerror}") from None
    start = state.positions[state.robot(robot).start + index]
    _report(args.track, track, (robot, index, dist), start, steps, params)
    print(f"wrote {args.out}: push {len(new.pushes)} appended ({label})")
    return 0


def _report(
    name: str,
    track: Track,
    point: tuple[str, int, float],
    start: np.ndarray,
    steps: tuple[int, ...] | None,
    params: ModelParams,
) -> None:
    """Print what was imported: the track, the stress point (robot, index, distance um) and when
    it reaches the track's end; warn on stderr where the replay would not follow the track."""
    robot, index, dist = point
    length = float(np.sum(np.hypot(*np.diff(np.asarray(track.xy_um), axis=0).T)))
    duration = track.time_s[-1] - track.time_s[0]
    print(
        f"{name}: {len(track.time_s)} rows, {duration:g} s, path {length:.4g} um "
        f"(mean {length / duration:.4g} um/s; the model moves at most {params.speed_um_per_s:g} um/s)"
    )
    print(
        f"stress point: robot {robot!r} point {index} at ({start[0]:.4g}, {start[1]:.4g}) um, "
        f"{dist:.3g} um from the first tracked position"
    )
    reach = catch_up_step(start, track, steps, params.step_length_um, params.max_steps)
    if reach is None:
        print(
            f"warning: the stress point would not reach the track's end within model.max_steps = "
            f"{params.max_steps} steps; a replay stops there, not converged",
            file=sys.stderr,
        )
    elif steps:
        lag = reach - (steps[-1] + 1)
        note = f"; it lags the track by {lag} step(s) ({lag * params.dt_s:g} s)" if lag > 0 else ""
        print(
            f"measured timing: the track ends at step {steps[-1] + 1}, "
            f"the stress point gets there at step {reach}{note}"
        )
    else:
        print(
            f"geometry only: the stress point covers the track in {reach} steps ({reach * params.dt_s:g} s)"
        )
    if dist > 2 * params.rest_length_um:
        print(
            f"warning: the first tracked position is {dist:.3g} um from the nearest robot point; "
            "check that the track and the scene use the same coordinates (um)",
            file=sys.stderr,
        )
