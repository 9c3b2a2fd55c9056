"""Reading a tracked stress point from a particle tracker's CSV export.

The file needs a header row naming at least the columns ``time_s``,
``x_um`` and ``y_um`` (in any order; other columns are ignored, so a
tracker's full export can be used as it is). Every data row must give
finite numbers in those columns, with time strictly increasing; at least
two rows are needed. Blank lines and ``#`` comment lines are skipped. Every problem is an
:class:`~sim_core.errors.InputError` naming the file, the line and the
column.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass

import numpy as np

from sim_core.errors import InputError
from sim_core.model.params import MAX_COORDINATE_UM, MAX_TIME_S

from .csv_rows import PLAIN_NUMBER, column_index, data_rows, number
from .userfile import MAX_INPUT_MB, read_user_text

TRACK_COLUMNS = ("time_s", "x_um", "y_um")
PLAIN_NUMBER_LINES = re.compile(rf"(?:(?:{PLAIN_NUMBER.pattern})\n)*(?:{PLAIN_NUMBER.pattern})")


@dataclass(frozen=True)
class Track:
    """A tracked point: times (s) and positions (um), one per data row, time increasing."""

    time_s: tuple[float, ...]
    xy_um: tuple[tuple[float, float], ...]
    lines: tuple[int, ...]
    """The file line of each row (1 = the header), for messages."""


def read_track(path: str | os.PathLike[str], max_mb: float = MAX_INPUT_MB) -> Track:
    """Read and validate a track CSV (at most ``max_mb`` MB); raise :class:`InputError` on any problem."""
    return parse_track(read_user_text(path, "a CSV file", max_mb), str(path))


def parse_track(text: str, where: str = "<track>") -> Track:
    """Parse track CSV text; ``where`` names it in errors."""
    rows = data_rows(text, where)
    if not rows:
        raise InputError(
            where, "line 1", f"expected a header row {','.join(TRACK_COLUMNS)}, found an empty file"
        )
    header_line, header = rows[0]
    col = column_index(where, header_line, header, TRACK_COLUMNS)
    fast = _plain_track(rows[1:], col)
    if fast is not None:
        return fast
    times: list[float] = []
    points: list[tuple[float, float]] = []
    lines: list[int] = []
    for n, row in rows[1:]:
        values = {
            "time_s": number(where, n, "time_s", row, col["time_s"], limit=MAX_TIME_S, unit="s"),
            "x_um": number(where, n, "x_um", row, col["x_um"]),
            "y_um": number(where, n, "y_um", row, col["y_um"]),
        }
        t = values["time_s"]
        if times and not t > times[-1]:
            raise InputError(
                where,
                f"line {n}, column time_s",
                f"expected time to increase: got {t!r} after {times[-1]!r} (line {lines[-1]})",
            )
        times.append(t)
        points.append((values["x_um"], values["y_um"]))
        lines.append(n)
    if len(times) < 2:
        raise InputError(
            where, "rows", f"expected at least 2 tracked rows after the header, got {len(times)}"
        )
    return Track(tuple(times), tuple(points), tuple(lines))


def _plain_track(rows: list[tuple[int, list[str]]], col: dict[str, int]) -> Track | None:
    """The track in a few vectorised passes when every row is valid (None otherwise: the
    row-by-row reader then names the first problem). Linear in the rows."""
    if len(rows) < 2:
        return None
    try:
        cells = {name: [row[k] for _, row in rows] for name, k in col.items()}
    except IndexError:
        return None
    for values in cells.values():
        lines = "\n".join(v.strip() for v in values)
        # A quoted cell may hold a line break: then the lines are not the cells.
        if lines.count("\n") != len(values) - 1 or not PLAIN_NUMBER_LINES.fullmatch(lines):
            return None
    t = np.array(list(map(float, cells["time_s"])))
    xy = np.column_stack(
        (np.array(list(map(float, cells["x_um"]))), np.array(list(map(float, cells["y_um"]))))
    )
    if not (np.isfinite(t).all() and np.isfinite(xy).all()):
        return None
    if np.abs(t).max() > MAX_TIME_S or np.abs(xy).max() > MAX_COORDINATE_UM or not (np.diff(t) > 0).all():
        return None
    return Track(tuple(t.tolist()), tuple(map(tuple, xy.tolist())), tuple(n for n, _ in rows))
