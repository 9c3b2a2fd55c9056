"""The files of ``loop``: rounds.csv, loop.json, the executed pushes as a scene, the waypoints.

Units: um (distances also as % of the robot's length), s.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sim_core.files import atomic_write_text, save_scene
from sim_core.model import PushSpec, Scene
from sim_core.studies import LoopResult, LoopRound

ROUND_COLUMNS = (
    "round",
    "pushes",
    "path_um",
    "mean_um",
    "max_um",
    "mean_pct",
    "max_pct",
    "true_mean_um",
    "true_max_um",
    "prediction_mean_um",
    "prediction_max_um",
    "planned_mean_um",
    "seconds",
    "model_alpha",
    "model_threshold",
    "refit_alpha",
    "refit_threshold",
    "refit_before_um",
    "refit_after_um",
    "refit_adopted",
)
"""rounds.csv: distances of the observed shape to the target (``mean_*``, ``max_*``), of the
plant's own shape (``true_*``), the prediction error (the model's shape after the round's push
against the observed one) and what the round's plan promised; round 0 is the start. ``model_*``:
the alpha and threshold the round planned with; ``refit_*`` (``--refit``, from round 2): what the
fit to every observation so far found, its mean distance to them with the model's values before
and with the fitted ones (um), and whether the model took them (1) or kept its own (0)."""
WAYPOINT_COLUMNS = ("time_s", "x_um", "y_um")


def _csv_text(header: Iterable[str], rows: Iterable[Iterable[Any]]) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    return buf.getvalue()


def _num(value: float | None) -> str:
    """A number as the CSV writes it (``repr`` round-trips a float; empty for none)."""
    return "" if value is None or not math.isfinite(value) else repr(float(value))


def round_row(r: LoopRound) -> list[str]:
    """One row of rounds.csv."""
    err, promised = r.prediction_error, r.planned_distance
    return [
        str(r.round),
        str(r.pushes),
        _num(r.path_um),
        _num(r.observed.mean_um),
        _num(r.observed.max_um),
        _num(r.observed.mean_pct),
        _num(r.observed.max_pct),
        _num(r.true.mean_um),
        _num(r.true.max_um),
        _num(err.mean_um if err else None),
        _num(err.max_um if err else None),
        _num(promised.mean_um if promised else None),
        f"{r.seconds:.3f}",
        *(_num(v) for v in (r.model_params or (None, None))),
        *_refit_cells(r),
    ]


def _refit_cells(r: LoopRound) -> list[str]:
    """The round's refit columns (empty without a refit)."""
    f = r.refit
    if f is None:
        return [""] * 5
    return [_num(f.alpha), _num(f.threshold), _num(f.before_um), _num(f.after_um), str(int(f.adopted))]


def rounds_csv_text(result: LoopResult) -> str:
    """rounds.csv."""
    return _csv_text(ROUND_COLUMNS, (round_row(r) for r in result.rounds))


def waypoints_csv_text(
    paths: Sequence[tuple[np.ndarray, Sequence[Sequence[float]]]], speed_um_per_s: float
) -> str:
    """``time_s,x_um,y_um`` along one stress point's paths, push after push, at ``speed_um_per_s``.

    ``paths[k]`` is (its place when push ``k`` starts, its waypoints); time 0 is the first
    push's start and each push starts, in time, where the one before ended.
    """
    rows: list[list[str]] = []
    t = 0.0
    for start, waypoints in paths:
        pts = np.vstack([np.asarray(start, dtype=np.float64), np.asarray(waypoints).reshape(-1, 2)])
        step = np.hypot(*np.diff(pts, axis=0).T)
        times = t + np.concatenate(([0.0], np.cumsum(step))) / speed_um_per_s
        skip = 1 if rows else 0  # a push's first row is the last row of the push before
        rows += [[_num(tt), _num(x), _num(y)] for tt, (x, y) in zip(times[skip:], pts[skip:])]
        t = float(times[-1])
    return _csv_text(WAYPOINT_COLUMNS, rows)


Paths = list[tuple[np.ndarray, Sequence[Sequence[float]]]]
"""One stress point's (start, waypoints) per push, um."""


def longest_stress_paths(pushes: Sequence[PushSpec], starts: Sequence[Sequence[Sequence[float]]]) -> Paths:
    """The paths of the stress point that travels farthest over ``pushes`` (the one a stage
    or coil drives); ``starts[k][j]`` is stress point ``j``'s place when push ``k`` starts.
    Every push drives the same points in the same order (as ``plan`` and ``loop`` make them)."""
    if not pushes:
        return []
    per: list[Paths] = [[] for _ in pushes[0].stress]
    for push, where in zip(pushes, starts):
        for j, s in enumerate(push.stress):
            per[j].append((np.asarray(where[j], dtype=np.float64), s.path_um))

    def travel(paths: Paths) -> float:
        return sum(
            float(np.hypot(*np.diff(np.vstack([a, np.reshape(w, (-1, 2))]), axis=0).T).sum())
            for a, w in paths
        )

    return max(per, key=travel)


def executed_scene(plant: Scene, result: LoopResult, target: str) -> Scene:
    """The plant's scene with the pushes the loop carried out (``replay`` runs it)."""
    d = result.rounds[-1].true
    return Scene(
        params=plant.params,
        robots=plant.robots,
        pushes=result.executed,
        name=f"{plant.name}-loop",
        description=f"The pushes main.py loop carried out toward the target {target} "
        f"(final mean distance {d.mean_um:.2f} um, {d.mean_pct:.2f} % of the robot's length).",
        material=plant.material,
        view=plant.view,
        rod=plant.rod,
    )


def loop_json(settings: Mapping[str, Any], result: LoopResult) -> dict[str, Any]:
    """loop.json: the settings, how the loop ended, the open-loop baseline."""
    last = result.rounds[-1]
    return {
        "settings": dict(settings),
        "result": {
            "stopped": result.stopped,
            "rounds": last.round,
            "pushes": last.pushes,
            "path_um": last.path_um,
            "observed": last.observed.to_dict(),
            "true": last.true.to_dict(),
            "seconds_per_round": _per_round(result),
        },
        "refits": [{"round": r.round, **r.refit.record()} for r in result.rounds if r.refit is not None],
        "open_loop": {
            "pushes": len(result.open_loop.pushes),
            "observed": result.open_loop.observed.to_dict(),
            "true": result.open_loop.true.to_dict(),
        },
    }


def _per_round(result: LoopResult) -> float:
    done = [r.seconds for r in result.rounds if r.round > 0]
    return round(sum(done) / len(done), 3) if done else 0.0


def write_loop_files(
    folder: Path, plant: Scene, result: LoopResult, settings: Mapping[str, Any], target: str
) -> list[str]:
    """Write rounds.csv, loop.json, executed.json and waypoints.csv into ``folder``; their names."""
    atomic_write_text(folder / "rounds.csv", rounds_csv_text(result))
    atomic_write_text(folder / "loop.json", json.dumps(loop_json(settings, result), indent=2) + "\n")
    save_scene(executed_scene(plant, result, target), folder / "executed.json")
    done = [r for r in result.rounds if r.executed is not None]
    paths = longest_stress_paths(
        [r.executed for r in done if r.executed is not None], [r.starts for r in done]
    )
    text = waypoints_csv_text(paths, plant.params.speed_um_per_s)
    atomic_write_text(folder / "waypoints.csv", text)
    return ["rounds.csv", "loop.json", "executed.json", "waypoints.csv"]
