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

from sim_core.chain import ChainState
from sim_core.errors import InputError
from sim_core.track_csv import Track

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
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = TIMING_HELP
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
    t0 = time_s[0]
    return tuple(math.floor((t - t0) / dt_s + 1e-9) for t in time_s)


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
    or None if that is beyond ``max_steps`` (the push would stop at the step limit)."""
    from sim_core.path import StressPath

    path = StressPath(start, step_um)
    for k, xy in enumerate(track.xy_um):
        path.add(xy, steps[k] if steps else 0)
    n = 0
    while not path.reached_end(n):
        if n >= max_steps:
            return None
        n += 1
        path.advance(n)
        if path.arc_um >= path.available_um(n) and path.arc_um < path.length_um:
            # Waiting for the next waypoint: nothing moves until it is known, so skip there.
            pending = [a for a, c in zip(path.known_after, path.cum) if c > path.arc_um]
            n = max(n, min(pending[0], max_steps))
    return n


def run(args: argparse.Namespace) -> int:
    """Append the tracked push to the scene and write the new scene; return the exit status."""
    from sim_core.push import PushSpec, StressSpec
    from sim_core.runner import run_scene
    from sim_core.scene import load_scene, save_scene, scene_from_dict
    from sim_core.track_csv import read_track

    from .staging import check_out_given

    check_out_given(args.out, what="a scene file path")
    scene = load_scene(args.scene)
    track = read_track(args.track)
    names = [r.name for r in scene.robots]
    if args.robot is not None and args.robot not in names:
        raise InputError(
            "command line",
            "--robot",
            f"expected a robot of {args.scene} ({', '.join(names)}), got {args.robot!r}",
        )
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
    length = float(np.sum(np.hypot(*np.diff(np.asarray(track.xy_um), axis=0).T)))
    duration = track.time_s[-1] - track.time_s[0]
    print(
        f"{args.track}: {len(track.time_s)} rows, {duration:g} s, path {length:.4g} um "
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
    print(f"wrote {args.out}: push {len(new.pushes)} appended ({label})")
    return 0
