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

import io
import os

import numpy as np

from sim_core.errors import InputError
from sim_core.model.params import MAX_COORDINATE_UM

from .csv_rows import column_index, data_rows, number
from .userfile import MAX_INPUT_MB, read_user_text

NO_ROBOT = ""
"""Key of the one shape of a file without a ``robot`` column."""


def read_shapes(path: str | os.PathLike[str], max_mb: float = MAX_INPUT_MB) -> dict[str, np.ndarray]:
    """Shapes of a CSV file (at most ``max_mb`` MB): robot name -> (n, 2) polyline in um.

    A file without a ``robot`` column gives one shape under :data:`NO_ROBOT`.
    """
    return shapes_from_text(read_user_text(path, "a CSV file (header x_um,y_um)", max_mb), str(path))


def shapes_from_text(text: str, where: str = "<csv>") -> dict[str, np.ndarray]:
    """Parse CSV text (see the module docstring); ``where`` names it in errors."""
    plain = _plain_shape(text)
    if plain is not None:
        return {NO_ROBOT: plain}
    rows = data_rows(text, where)
    if not rows:
        raise InputError(where, "", "empty file; expected a header x_um,y_um and at least 2 rows")
    header_line, header = rows[0]
    col = column_index(where, header_line, header, ("x_um", "y_um"), optional=("robot",))
    ix, iy = col["x_um"], col["y_um"]
    ir = col.get("robot")
    shapes: dict[str, list[tuple[float, float]]] = {}
    first_line: dict[str, int] = {}
    for line, row in rows[1:]:
        if len(row) < len(header):
            raise InputError(
                where, f"line {line}", f"expected {len(header)} columns ({','.join(header)}), got {len(row)}"
            )
        x = number(where, line, "x_um", row, ix)
        y = number(where, line, "y_um", row, iy)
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


_PLAIN_BODY = str.maketrans("", "", "0123456789+-.eE, \t\n")
"""Deletes every character a plain file's data rows may hold (digits, signs, points, exponents,
commas, spaces, newlines): what is left after it marks a file for the row-by-row reader."""


def _plain_shape(text: str) -> np.ndarray | None:
    """The one (n, 2) shape of a plain file, read in one NumPy call; None where the row-by-row
    reader must decide (a robot column, a comment line, quotes, letters other than an exponent,
    a row of more or fewer cells than the header, a number it refuses, fewer than 2 rows, zero
    length).

    A 10^5-row observed curve takes about a second row by row and a few tenths here. The values
    are the row-by-row reader's to the bit: NumPy parses each cell with a correctly rounded
    conversion, as ``float`` does, and only cells made of the characters of a plain number reach
    it; a cell the row-by-row reader would refuse makes NumPy fail or the checks below send the
    file back, so every refusal keeps its one-line message naming the line.
    """
    text = text.replace("\r\n", "\n")
    head, newline, body = text.partition("\n")
    if (
        not newline
        or not body.strip()
        or '"' in head
        or head.lstrip().startswith("#")
        or body.translate(_PLAIN_BODY)
    ):
        return None
    names = [h.strip().lower() for h in head.split(",")]
    if "robot" in names or "x_um" not in names or "y_um" not in names:
        return None
    try:
        # Every column (all numbers here), so a row of fewer or more cells than the header makes
        # loadtxt fail and goes back to the row-by-row reader with the rest of the file.
        cells = np.loadtxt(io.StringIO(body), delimiter=",", dtype=np.float64, ndmin=2, comments=None)
    except ValueError:
        return None
    if cells.shape[1] != len(names) or len(cells) < 2:
        return None
    xy = np.ascontiguousarray(cells[:, [names.index("x_um"), names.index("y_um")]])
    if not bool(np.isfinite(xy).all()) or bool((np.abs(xy) > MAX_COORDINATE_UM).any()):
        return None
    if not float(np.abs(np.diff(xy, axis=0)).sum()) > 0:
        return None
    return xy
