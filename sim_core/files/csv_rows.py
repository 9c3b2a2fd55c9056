"""The parts of reading a CSV file that every CSV input shares (tracks, targets, shapes).

Rows keep their file line number so that every message can name it; blank
lines and lines starting with ``#`` are skipped; numbers must be finite.
"""

from __future__ import annotations

import csv
import io
import math
import re
from collections.abc import Sequence

from sim_core.errors import InputError
from sim_core.model.params import MAX_COORDINATE_UM

PLAIN_NUMBER = re.compile(r"[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?|[+-]?(?i:nan|inf|infinity)")
"""What a CSV cell may hold as a number: ASCII decimal or exponent notation (Python's
``float`` would also take ``1_000`` and full-width or Arabic-Indic digits). The words
nan and inf pass here so that they are refused as *not finite*, naming the value."""


def data_rows(text: str, where: str = "<csv>") -> list[tuple[int, list[str]]]:
    """``(line, cells)`` for every non-blank, non-comment line (line 1 is the first).

    A line the csv module cannot parse (an unclosed quote, a field of over
    128 kB) is an :class:`InputError` naming it.
    """
    rows = []
    reader = csv.reader(io.StringIO(text))
    try:
        for row in reader:
            if any(c.strip() for c in row) and not row[0].lstrip().startswith("#"):
                rows.append((reader.line_num, row))
    except csv.Error as err:
        raise InputError(where, f"line {reader.line_num}", f"expected CSV text: {err}") from None
    return rows


def column_index(
    where: str, line: int, header: Sequence[str], required: Sequence[str], optional: Sequence[str] = ()
) -> dict[str, int]:
    """Positions of the required (and present optional) columns in a header row.

    Names are matched without surrounding spaces and case. A missing column is
    an :class:`InputError` naming the line, the columns expected and the ones found.
    """
    names = [h.strip().lower() for h in header]
    missing = [c for c in required if c not in names]
    if missing:
        hint = ""
        if len(names) == 1 and any(sep in names[0] for sep in ";\t"):
            hint = " (columns must be separated by commas)"
        wanted = ", ".join(required) + (f" (optional: {', '.join(optional)})" if optional else "")
        raise InputError(
            where,
            f"line {line} (header)",
            f"expected columns {wanted} in any order, others allowed; missing {', '.join(missing)}; "
            f"found {','.join(h.strip() for h in header)!r}{hint}",
        )
    return {c: names.index(c) for c in (*required, *optional) if c in names}


def number(
    where: str,
    line: int,
    column: str,
    row: Sequence[str],
    k: int,
    limit: float = MAX_COORDINATE_UM,
    unit: str = "um",
) -> float:
    """The finite number in cell ``k`` of ``row``, at most ``limit`` in size, or an
    :class:`InputError` naming line and column (coordinates by default, in um)."""
    field = f"line {line}, column {column}"
    if k >= len(row) or not row[k].strip():
        raise InputError(where, field, "expected a number, found an empty field")
    raw = row[k].strip()
    try:
        if not PLAIN_NUMBER.fullmatch(raw):
            raise ValueError(raw)
        value = float(raw)
    except ValueError:
        raise InputError(
            where,
            field,
            f"expected a number, got {raw[:30]!r} (ASCII decimal or exponent notation: 12.5, 1.25e1)",
        ) from None
    if not math.isfinite(value):
        raise InputError(where, field, f"expected a finite number, got {raw[:30]!r}")
    if abs(value) > limit:
        raise InputError(where, field, f"expected a value within +-{limit:g} {unit}, got {raw[:30]!r}")
    return value
