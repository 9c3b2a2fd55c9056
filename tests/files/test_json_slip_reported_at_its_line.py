"""A JSON slip in a scene file is reported at its own line, in words."""

from __future__ import annotations

from pathlib import Path

import pytest

from sim_core.errors import InputError
from sim_core.files.scene import load_scene

GOOD = """{
  "format": "mfcr-scene",
  "version": 1,
  "robots": [
    {"name": "r", "polyline_um": [[0, 0], [50, 0]]}
  ]
}
"""


def _error(tmp_path: Path, text: str) -> str:
    path = tmp_path / "s.json"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as info:
        load_scene(path)
    return str(info.value)


def test_trailing_comma_is_named_at_its_line(tmp_path: Path) -> None:
    # Line 5 ends with "}," and line 6 closes the list: the fault is the comma on line 5.
    text = GOOD.replace('[50, 0]]}\n', '[50, 0]]},\n')
    message = _error(tmp_path, text)
    assert "line 5:" in message and "trailing comma" in message, message
    # In an object: line 3 ends with "1," before the closing brace on line 4.
    message = _error(tmp_path, '{\n  "format": "mfcr-scene",\n  "version": 1,\n}\n')
    assert "line 3:" in message and "trailing comma before '}'" in message, message


def test_missing_comma_is_named_at_the_line_that_lacks_it(tmp_path: Path) -> None:
    text = GOOD.replace('"version": 1,', '"version": 1')  # line 3 lacks its comma
    message = _error(tmp_path, text)
    assert "line 3:" in message and "missing ','" in message, message


def test_other_faults_keep_the_decoders_position(tmp_path: Path) -> None:
    message = _error(tmp_path, GOOD.replace('"version": 1', '"version": @'))
    assert "line 3:" in message and "Expecting value" in message, message
