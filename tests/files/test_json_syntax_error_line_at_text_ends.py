"""The line and the words of a JSON syntax error, at the edges of the text (in process).

Worked out by hand: the decoder's position for each text, and the line of the fault
that :func:`sim_core.files.json_errors.describe` moves the report to.
"""

from __future__ import annotations

import pytest

from sim_core.errors import InputError
from sim_core.files.scene import scene_from_text


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        # A comma right before the bracket, no blank between them.
        ('{"a": [1,]}', "line 1: invalid JSON: trailing comma before ']' (remove the last ',')"),
        ('{"a": 1,}', "line 1: invalid JSON: trailing comma before '}' (remove the last ',')"),
        # Leading blank lines count: the comma is on line 3, the bracket on line 4.
        ('\n\n{"a": 1,\n}', "line 3: invalid JSON: trailing comma before '}' (remove the last ',')"),
        # Cut right after a comma: nothing to remove, the rest is missing.
        ("[1,", "line 1: truncated JSON: Expecting value"),
        ('{\n"a": [1,', "line 2: truncated JSON: Expecting value"),
        # A comma followed by something that is not a value nor a bracket.
        ("[1,X]", "line 1: invalid JSON: Expecting value"),
        # A missing comma at the end of line 2, after a leading blank line.
        ('\n{"a": 1\n"b": 2}', "line 2: invalid JSON: missing ',' at the end of this line"),
        # Missing comma on the same line: the decoder's own words and line.
        ('{"a": 1 "b": 2}', "line 1: invalid JSON: Expecting ',' delimiter"),
    ],
    ids=[
        "comma-bracket",
        "comma-brace",
        "leading-blank-lines",
        "cut-after-comma",
        "cut-after-comma-line-2",
        "comma-then-junk",
        "missing-comma-after-blank-line",
        "missing-comma-same-line",
    ],
)
def test_a_syntax_error_is_named_at_its_line(text: str, expected: str) -> None:
    with pytest.raises(InputError) as info:
        scene_from_text(text, "s.json")
    assert str(info.value) == f"s.json: {expected}"
