"""Result files of a scene run: ``result.json`` and the CSV tables.

Shared by every batch command (replay, sweep, plan, fit), so that a result
means the same thing wherever it was written. Positions are in um. Floats
are written as Python's ``repr`` (shortest text that reads back to the same
double), so a result file loaded again equals the run bit for bit.

Point references name the robot and the point's index within that robot
(0 = the first point of its polyline), never the flat index of the state.
"""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Iterable
from typing import Any

from sim_core.files import atomic_write_text
from sim_core.model import ChainState, SceneResult

RESULT_FORMAT = "mfcr-result"
RESULT_VERSION = 1
FINAL_COLUMNS = ("robot", "index", "x_um", "y_um")
PUSH_COLUMNS = ("robot", "index", "x_um", "y_um", "displacement_um", "role")


def point_refs(state: ChainState, flat: Iterable[int]) -> list[dict[str, Any]]:
    """Flat point indices as ``{"robot": name, "index": i}`` (index within the robot)."""
    out = []
    for f in flat:
        robot = state.robot_of(int(f))
        out.append({"robot": robot.name, "index": int(f) - robot.start})
    return out


def result_to_dict(result: SceneResult) -> dict[str, Any]:
    """The JSON-ready content of ``result.json`` for one scene run.

    Keys: ``format``, ``version``, ``scene`` (name), ``scene_file``,
    ``model`` (the parameters used), ``converged`` (every push stationary),
    ``final_um`` (robot name -> [[x_um, y_um], ...] after the last push) and
    ``pushes``: per push in order ``label``, ``steps`` (time steps taken),
    ``stationary``, ``reason`` (within_threshold | fixed_point |
    step_limit | diverged, and under the rod reading equilibrium |
    not_converged), ``stress`` and ``threshold_points`` (point references) and
    ``roles`` (robot name -> role name per point at the push's end). Under
    the rod reading ``model.rod`` is the rod block and each push has
    ``rod``: Newton iterations per step, the step that failed (0: none) and
    the force each probe exerted at the end (``force_nN``).
    """
    state = result.state
    scene = result.scene
    pushes = []
    for spec, push in zip(scene.pushes, result.pushes):
        names = push.role_names()
        pushes.append(
            {
                "label": spec.label,
                "steps": push.steps,
                "stationary": push.stationary,
                "reason": push.reason,
                "stress": point_refs(state, push.stress),
                "threshold_points": point_refs(state, push.threshold_points),
                "roles": {r.name: names[r.start : r.stop] for r in state.robots},
            }
        )
    model = scene.params.to_dict()
    if scene.rod is not None:
        model["rod"] = scene.rod.to_dict()
        for entry, push in zip(pushes, result.pushes):
            entry["rod"] = rod_push_summary(state, push)
    return {
        "format": RESULT_FORMAT,
        "version": RESULT_VERSION,
        "scene": scene.name,
        "scene_file": scene.source,
        "model": model,
        "converged": result.converged,
        "final_um": {name: pts.tolist() for name, pts in result.final_points().items()},
        "pushes": pushes,
    }


def rod_push_summary(state: ChainState, push: Any) -> dict[str, Any]:
    """What the rod's solver found in one push: Newton iterations per step and the force
    (nN) each probe exerted at the end (pushes of the rod reading only)."""
    reactions = getattr(push, "reactions", None)
    forces = []
    if reactions is not None:
        for ref, s in zip(point_refs(state, push.stress), push.stress):
            forces.append({**ref, "force_nN": [float(v) for v in reactions[s]]})
    return {
        "newton_iterations": list(getattr(push, "newton_iterations", [])),
        "failed_step": int(getattr(push, "failed_step", 0)),
        "probe_forces": forces,
    }


def result_json_text(result: SceneResult) -> str:
    """``result.json`` as text (two-space indent, trailing newline)."""
    return json.dumps(result_to_dict(result), indent=2, allow_nan=False) + "\n"


def write_result_json(path: str | os.PathLike[str], result: SceneResult) -> None:
    """Write ``result.json`` for ``result`` to ``path`` atomically."""
    atomic_write_text(path, result_json_text(result))


def _csv_text(header: Iterable[str], rows: Iterable[Iterable[Any]]) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    for row in rows:
        # repr keeps every float exact (str would too in Python 3, but say it).
        writer.writerow([repr(v) if isinstance(v, float) else v for v in row])
    return buf.getvalue()


def final_csv_text(result: SceneResult) -> str:
    """``final.csv``: robot,index,x_um,y_um per point after the last push."""
    rows = []
    for name, pts in result.final_points().items():
        for i, (x, y) in enumerate(pts.tolist()):
            rows.append((name, i, x, y))
    return _csv_text(FINAL_COLUMNS, rows)


def push_csv_text(result: SceneResult, k: int) -> str:
    """The CSV of push ``k`` (0-based): every point at the push's end.

    Columns robot,index,x_um,y_um,displacement_um (distance moved during
    this push), role.
    """
    push = result.pushes[k]
    disp = push.displacement_um.tolist()
    names = push.role_names()
    final = push.final.tolist()
    rows = []
    for r in result.state.robots:
        for i in range(r.count):
            f = r.start + i
            rows.append((r.name, i, final[f][0], final[f][1], disp[f], names[f]))
    return _csv_text(PUSH_COLUMNS, rows)


def push_file_stem(k: int) -> str:
    """File name stem for push ``k`` (0-based): ``push-01``, ``push-02``, ..."""
    return f"push-{k + 1:02d}"


def write_final_csv(path: str | os.PathLike[str], result: SceneResult) -> None:
    """Write ``final.csv`` atomically."""
    atomic_write_text(path, final_csv_text(result))


def write_push_csv(path: str | os.PathLike[str], result: SceneResult, k: int) -> None:
    """Write push ``k``'s CSV (0-based) atomically."""
    atomic_write_text(path, push_csv_text(result, k))
