"""Reading a tracked stress point from a particle tracker's CSV export.

The file needs a header row naming at least the columns ``time_s``,
``x_um`` and ``y_um`` (in any order; other columns are ignored, so a
tracker's full export can be used as it is). Every data row must give
finite numbers in those columns, with time strictly increasing; at least
two rows are needed. Blank lines are skipped. Every problem is an
:class:`~sim_core.errors.InputError` naming the file, the line and the
column.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from pathlib import Path

from sim_core.errors import InputError

TRACK_COLUMNS = ("time_s", "x_um", "y_um")


@dataclass(frozen=True)
class Track:
    """A tracked point: times (s) and positions (um), one per data row, time increasing."""

    time_s: tuple[float, ...]
    xy_um: tuple[tuple[float, float], ...]
    lines: tuple[int, ...]
    """The file line of each row (1 = the header), for messages."""


def read_track(path: str | os.PathLike[str]) -> Track:
    """Read and validate a track CSV; raise :class:`InputError` on any problem."""
    where = str(path)
    try:
        text = Path(path).read_bytes().decode("utf-8-sig")
    except FileNotFoundError:
        raise InputError(where, "", "file not found") from None
    except IsADirectoryError:
        raise InputError(where, "", "expected a CSV file, found a folder") from None
    except UnicodeDecodeError:
        raise InputError(where, "", "expected UTF-8 CSV text, found binary data") from None
    except OSError as err:
        raise InputError(where, "", f"cannot read: {err.strerror}") from None
    return parse_track(text, where)


def parse_track(text: str, where: str = "<track>") -> Track:
    """Parse track CSV text; ``where`` names it in errors."""
    rows = [
        (n, row)
        for n, row in enumerate(csv.reader(text.splitlines()), start=1)
        if any(c.strip() for c in row)
    ]
    if not rows:
        raise InputError(
            where, "line 1", f"expected a header row {','.join(TRACK_COLUMNS)}, found an empty file"
        )
    header_line, header = rows[0]
    names = [h.strip() for h in header]
    missing = [c for c in TRACK_COLUMNS if c not in names]
    if missing:
        raise InputError(
            where,
            f"line {header_line} (header)",
            f"expected columns {', '.join(TRACK_COLUMNS)} (any order, others allowed); "
            f"missing {', '.join(missing)}" + _separator_hint(names),
        )
    col = {c: names.index(c) for c in TRACK_COLUMNS}
    times: list[float] = []
    points: list[tuple[float, float]] = []
    lines: list[int] = []
    for n, row in rows[1:]:
        values = {c: _number(where, n, c, row, col[c]) for c in TRACK_COLUMNS}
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


def _number(where: str, line: int, name: str, row: list[str], k: int) -> float:
    field = f"line {line}, column {name}"
    if k >= len(row) or not row[k].strip():
        raise InputError(where, field, "expected a number, found an empty field")
    raw = row[k].strip()
    try:
        value = float(raw)
    except ValueError:
        raise InputError(where, field, f"expected a number, got {raw[:30]!r}") from None
    if not math.isfinite(value):
        raise InputError(where, field, f"expected a finite number, got {raw[:30]!r}")
    return value


def _separator_hint(names: list[str]) -> str:
    if len(names) == 1 and any(sep in names[0] for sep in ";\t"):
        return " (columns must be separated by commas)"
    return ""
