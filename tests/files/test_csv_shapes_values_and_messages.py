"""CSV shapes (targets, observed shapes) read in process: values and every message, whole."""

from __future__ import annotations

import numpy as np
import pytest

from sim_core.errors import InputError
from sim_core.files.csv_rows import column_index, data_rows, number
from sim_core.files.csv_shapes import NO_ROBOT, read_shapes, shapes_from_text
from tests.builders import message as refusal

HINT = " (ASCII decimal or exponent notation: 12.5, 1.25e1)"


def message(text: str) -> str:
    return refusal(shapes_from_text, text, "t.csv")


def test_shapes_with_and_without_a_robot_column() -> None:
    one = shapes_from_text("# a comment\n\nX_um , y_um,index\n0,0,0\n 1.5 ,2,1\n")
    assert list(one) == [NO_ROBOT]
    assert np.array_equal(one[NO_ROBOT], [[0.0, 0.0], [1.5, 2.0]])
    two = shapes_from_text("robot,x_um,y_um\na,0,0\nb,5,5\na,1,0\nb,6,5\n")
    assert list(two) == ["a", "b"]  # interleaved rows, each robot in its own order
    assert np.array_equal(two["a"], [[0, 0], [1, 0]]) and np.array_equal(two["b"], [[5, 5], [6, 5]])


def test_read_shapes_reads_the_file(tmp_path) -> None:
    path = tmp_path / "shape.csv"
    path.write_text("x_um,y_um\n0,0\n3,4\n")
    assert np.array_equal(read_shapes(path)[NO_ROBOT], [[0, 0], [3, 4]])
    with pytest.raises(InputError, match=r"none/shape\.csv: file not found$"):
        read_shapes(tmp_path / "none" / "shape.csv")


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("", "t.csv: empty file; expected a header x_um,y_um and at least 2 rows"),
        ("# only a comment\n", "t.csv: empty file; expected a header x_um,y_um and at least 2 rows"),
        ("x_um,y_um\n", "t.csv: line 1: expected at least 2 rows of points after the header"),
        (
            "x_um;y_um\n0;0\n",
            "t.csv: line 1 (header): expected columns x_um, y_um (optional: robot) in any order, others "
            "allowed; missing x_um, y_um; found 'x_um;y_um' (columns must be separated by commas)",
        ),
        (
            "x,y_um\n0,0\n",
            "t.csv: line 1 (header): expected columns x_um, y_um (optional: robot) in any order, others "
            "allowed; missing x_um; found 'x,y_um'",
        ),
        ("x_um,y_um\n0,0\n1\n", "t.csv: line 3: expected 2 columns (x_um,y_um), got 1"),
        ("x_um,y_um\n0,0\n1,\n", "t.csv: line 3, column y_um: expected a number, found an empty field"),
        (
            "x_um,y_um\n0,0\nabc,1\n",
            "t.csv: line 3, column x_um: expected a number, got 'abc'"
            " (ASCII decimal or exponent notation: 12.5, 1.25e1)",
        ),
        ("x_um,y_um\n0,0\n1,nan\n", "t.csv: line 3, column y_um: expected a finite number, got 'nan'"),
        (
            "x_um,y_um\n0,0\n1,2e9\n",
            "t.csv: line 3, column y_um: expected a value within +-1e+09 um, got '2e9'",
        ),
        (
            "robot,x_um,y_um\na,0,0\n,1,1\n",
            "t.csv: line 3: expected a robot name in column robot, got an empty cell",
        ),
        (
            "robot,x_um,y_um\na,0,0\na,1,1\nb,2,2\n",
            "t.csv: line 4: robot 'b' has only 1 point; expected at least 2 rows",
        ),
        ("x_um,y_um\n0,0\n", "t.csv: line 2: the shape has only 1 point; expected at least 2 rows"),
        ("x_um,y_um\n1,1\n1,1\n", "t.csv: line 2: the shape has zero length; expected distinct points"),
        (
            "robot,x_um,y_um\nb,1,1\nb,1,1\n",
            "t.csv: line 2: robot 'b' has zero length; expected distinct points",
        ),
        (
            'x_um,y_um\n"' + "9" * 140_000 + '",0\n',
            "t.csv: line 2: expected CSV text: field larger than field limit (131072)",
        ),
    ],
)
def test_every_bad_shape_file_is_one_line_naming_file_and_line(text: str, expected: str) -> None:
    assert message(text) == expected


def test_the_row_helpers_directly() -> None:
    assert data_rows("a,b\n\n  ,  \n# c\n1,2\n") == [(1, ["a", "b"]), (5, ["1", "2"])]
    assert column_index("f", 1, [" A ", "b", "c"], ("b", "a"), optional=("c", "d")) == {
        "b": 1,
        "a": 0,
        "c": 2,
    }
    assert number("f", 3, "t_s", ["", " 2.5 "], 1) == 2.5
    assert number("f", 3, "t_s", ["-1e9"], 0) == -1e9  # the limit itself is allowed
    with pytest.raises(InputError) as info:
        number("f", 3, "t_s", ["12"], 0, limit=10.0, unit="s")
    assert str(info.value) == "f: line 3, column t_s: expected a value within +-10 s, got '12'"
    with pytest.raises(InputError) as info:
        number("f", 4, "t_s", ["1"], 1)
    assert str(info.value) == "f: line 4, column t_s: expected a number, found an empty field"
    long = "9" * 40 + "x"
    with pytest.raises(InputError) as info:
        number("f", 5, "x_um", [long], 0)
    assert str(info.value) == f"f: line 5, column x_um: expected a number, got {long[:30]!r}{HINT}"
