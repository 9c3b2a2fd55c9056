"""Where a JSON syntax error really is, in words a user acts on.

Python's decoder reports the position where it gave up, which for the two
commonest slips is the line *after* the fault: a trailing comma before ``}``
or ``]`` (the decoder stops at the bracket) and a missing comma at the end of
a line (it stops at the next line's first value). :func:`describe` moves the
report back to the line of the fault and names it.
"""

from __future__ import annotations

import json


def _line_of(text: str, pos: int) -> int:
    return text.count("\n", 0, pos) + 1


def _previous_token(text: str, pos: int) -> int:
    """Index of the last non-blank character before ``pos`` (-1 if none)."""
    k = min(pos, len(text)) - 1
    while k >= 0 and text[k] in " \t\r\n":
        k -= 1
    return k


def describe(text: str, err: json.JSONDecodeError) -> tuple[int, str]:
    """(line number, message) for a syntax error ``err`` raised on ``text``."""
    pos = err.pos
    prev = _previous_token(text, pos)
    here = text[pos] if pos < len(text) else ""
    if prev >= 0 and text[prev] == "," and here in ("}", "]"):  # not "" (a file cut after a comma)
        return _line_of(text, prev), f"trailing comma before '{here}' (remove the last ',')"
    if err.msg == "Expecting ',' delimiter" and prev >= 0 and _line_of(text, prev) < err.lineno:
        return _line_of(text, prev), "missing ',' at the end of this line"
    return err.lineno, err.msg
