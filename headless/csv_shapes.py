"""Read shapes (targets, observed shapes) from CSV polylines, strictly.

Format: a header row naming the columns, then one row per point, in order
along the polyline. Columns ``x_um`` and ``y_um`` are required; an optional
``robot`` column names the robot each row belongs to, so one file can hold
the shapes of several robots (the rows of one robot in polyline order; the
robots in any order, even interleaved). Other columns (for example an
``index`` written by an exporter) are ignored. Blank lines and lines
starting with ``#`` are skipped. Each robot needs at least 2 points, every
coordinate must be a finite number.

Every problem is an :class:`~sim_core.errors.InputError` naming the file and
the line.
"""

from __future__ import annotations

import csv
import io
import math
import os
from pathlib import Path

import numpy as np

from sim_core.errors import InputError

NO_ROBOT = ""
"""Key of the one shape of a file without a ``robot`` column."""


def read_shapes(path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """Shapes of a CSV file: robot name -> (n, 2) polyline in um.

    A file without a ``robot`` column gives one shape under :data:`NO_ROBOT`.
    """
    where = str(path)
    try:
        raw = Path(path).read_bytes()
    except FileNotFoundError:
        raise InputError(where, "", "file not found") from None
    except IsADirectoryError:
        raise InputError(where, "", "expected a CSV file, found a folder") from None
    except OSError as err:
        raise InputError(where, "", f"cannot read: {err.strerror}") from None
    if b"\x00" in raw:
        raise InputError(where, "", "expected CSV text (header x_um,y_um), found binary data")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise InputError(where, "", "expected UTF-8 CSV text (header x_um,y_um), found binary data") from None
    return shapes_from_text(text, where)


def shapes_from_text(text: str, where: str = "<csv>") -> dict[str, np.ndarray]:
    """Parse CSV text (see the module docstring); ``where`` names it in errors."""
    rows = [
        (n, row)
        for n, row in enumerate(csv.reader(io.StringIO(text)), start=1)
        if row and any(c.strip() for c in row) and not row[0].lstrip().startswith("#")
    ]
    if not rows:
        raise InputError(where, "", "empty file; expected a header x_um,y_um and at least 2 rows")
    header_line, header = rows[0]
    names = [c.strip().lower() for c in header]
    for required in ("x_um", "y_um"):
        if required not in names:
            raise InputError(
                where,
                f"line {header_line}",
                "expected a header row with columns x_um,y_um (and optionally robot), "
                f"got {','.join(header)!r}",
            )
    ix, iy = names.index("x_um"), names.index("y_um")
    ir = names.index("robot") if "robot" in names else None
    shapes: dict[str, list[tuple[float, float]]] = {}
    first_line: dict[str, int] = {}
    for line, row in rows[1:]:
        if len(row) < len(header):
            raise InputError(
                where, f"line {line}", f"expected {len(header)} columns ({','.join(header)}), got {len(row)}"
            )
        x = _number(row[ix], where, line, "x_um")
        y = _number(row[iy], where, line, "y_um")
        name = row[ir].strip() if ir is not None else NO_ROBOT
        if ir is not None and not name:
            raise InputError(
                where, f"line {line}", "expected a robot name in column robot, got an empty cell"
            )
        shapes.setdefault(name, []).append((x, y))
        first_line.setdefault(name, line)
    if not shapes:
        raise InputError(where, f"line {header_line}", "expected at least 2 rows of points after the header")
    for name, pts in shapes.items():
        if len(pts) < 2:
            who = f"robot {name!r}" if name else "the shape"
            raise InputError(
                where, f"line {first_line[name]}", f"{who} has only 1 point; expected at least 2 rows"
            )
        arr = np.asarray(pts, dtype=np.float64)
        if not float(np.abs(np.diff(arr, axis=0)).sum()) > 0:
            who = f"robot {name!r}" if name else "the shape"
            raise InputError(
                where, f"line {first_line[name]}", f"{who} has zero length; expected distinct points"
            )
    return {name: np.asarray(pts, dtype=np.float64) for name, pts in shapes.items()}


def _number(cell: str, where: str, line: int, column: str) -> float:
    try:
        value = float(cell)
    except ValueError:
        raise InputError(
            where, f"line {line}", f"expected a number in column {column}, got {cell.strip()!r}"
        ) from None
    if not math.isfinite(value):
        raise InputError(
            where, f"line {line}", f"expected a finite number in column {column}, got {cell.strip()!r}"
        )
    return value


def shapes_to_csv(shapes: dict[str, np.ndarray]) -> str:
    """CSV text for shapes (with a ``robot`` column unless the one key is :data:`NO_ROBOT`)."""
    with_robot = list(shapes) != [NO_ROBOT]
    lines = ["robot,x_um,y_um" if with_robot else "x_um,y_um"]
    for name, pts in shapes.items():
        for x, y in np.asarray(pts, dtype=np.float64):
            lines.append(f"{name},{x:.6g},{y:.6g}" if with_robot else f"{x:.6g},{y:.6g}")
    return "\n".join(lines) + "\n"
