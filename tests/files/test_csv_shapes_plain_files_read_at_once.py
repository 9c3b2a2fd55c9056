"""A plain shapes CSV (no robot column, numbers only) is read in one NumPy call: the same bits
as the row-by-row reader, and every file that reader would refuse still gets its message.

Bugs caught: NumPy's number conversion rounding differently from ``float`` (a fitted
observation moved by an ulp), a refused cell (inf, 1e999, over the coordinate limit, a short or
long row, ``1e``) slipping through the fast path as a value, a CRLF or blank-line file read
differently, the robot column ignored.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sim_core.errors import InputError
from sim_core.files import csv_shapes
from sim_core.files.csv_shapes import NO_ROBOT, shapes_from_text


def strict(text: str) -> dict[str, np.ndarray]:
    """What the row-by-row reader gives (the fast path switched off)."""
    saved = csv_shapes._plain_shape
    csv_shapes._plain_shape = lambda text: None
    try:
        return shapes_from_text(text, "t.csv")
    finally:
        csv_shapes._plain_shape = saved


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and bool(np.array_equal(a.view(np.uint64), b.view(np.uint64)))


coordinate = st.floats(min_value=-1e9, max_value=1e9, allow_nan=False, allow_infinity=False)


@pytest.mark.slow  # about 1 s of examples
@settings(max_examples=40)
@given(
    st.lists(st.tuples(coordinate, coordinate), min_size=2, max_size=40),
    st.sampled_from(["{!r}", "{:.17g}", "{:.6g}", "{:.3e}", "{:.4f}"]),
    st.booleans(),
    st.booleans(),
)
def test_plain_numbers_read_at_once_give_the_row_readers_bits(
    points: list[tuple[float, float]], form: str, crlf: bool, index: bool
) -> None:
    head = "index,x_um,y_um" if index else "X_um , y_um"
    rows = [
        (f"{k}," if index else "") + form.format(x) + "," + form.format(y) for k, (x, y) in enumerate(points)
    ]
    text = (head + "\n" + "\n".join(rows) + "\n").replace("\n", "\r\n" if crlf else "\n")
    fast = csv_shapes._plain_shape(text)
    try:
        expected = strict(text)[NO_ROBOT]
    except InputError:  # zero length (all points the same after formatting): refused by both
        assert fast is None
        return
    assert fast is not None  # the common case does take the fast path
    assert same_bits(fast, expected)


@pytest.mark.slow
@settings(max_examples=60)
@given(st.lists(st.text(alphabet="0123456789+-.eE ", max_size=6), min_size=4, max_size=8))
def test_any_cell_of_plain_characters_reads_as_the_row_reader_reads_it(cells: list[str]) -> None:
    """Cells made of the characters the fast path lets through, including nonsense ('1e', '+-',
    '1.2.3', '  '): where the row-by-row reader refuses, the fast path gives way to it."""
    text = "x_um,y_um\n" + "\n".join(f"{cells[k]},{cells[k + 1]}" for k in range(0, len(cells) - 1, 2)) + "\n"
    fast = csv_shapes._plain_shape(text)
    try:
        expected = strict(text)[NO_ROBOT]
    except InputError:
        assert fast is None
        return
    assert fast is None or same_bits(fast, expected)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("x_um,y_um\n0,0\n1e999,1\n", "t.csv: line 3, column x_um: expected a finite number, got '1e999'"),
        (
            "x_um,y_um\n0,0\n1000000000.0001,1\n",
            "t.csv: line 3, column x_um: expected a value within +-1e+09 um, got '1000000000.0001'",
        ),
        ("x_um,y_um\n0,0\n1\n", "t.csv: line 3: expected 2 columns (x_um,y_um), got 1"),
        ("x_um,y_um\n0,0\n1e,1\n", "t.csv: line 3, column x_um: expected a number, got '1e'"),
        ("x_um,y_um\n2,3\n2,3\n", "t.csv: line 2: the shape has zero length; expected distinct points"),
        ("x_um,y_um\n0,0\n", "t.csv: line 2: the shape has only 1 point; expected at least 2 rows"),
    ],
)
def test_refused_plain_files_keep_the_row_readers_message(text: str, message: str) -> None:
    assert csv_shapes._plain_shape(text) is None
    with pytest.raises(InputError) as err:
        shapes_from_text(text, "t.csv")
    assert str(err.value).startswith(message)


def test_the_coordinate_limit_itself_is_read_at_once() -> None:
    fast = csv_shapes._plain_shape("x_um,y_um\n-1e9,0\n1000000000,1\n")
    assert fast is not None and fast.tolist() == [[-1e9, 0.0], [1e9, 1.0]]


def test_a_longer_row_blank_lines_and_robot_columns_read_as_before() -> None:
    # A row with a cell more than the header: allowed by the row reader, left to it.
    assert csv_shapes._plain_shape("x_um,y_um\n0,0,7\n1,1\n") is None
    assert shapes_from_text("x_um,y_um\n0,0,7\n1,1\n")[NO_ROBOT].tolist() == [[0, 0], [1, 1]]
    # Blank lines are skipped by both.
    assert csv_shapes._plain_shape("x_um,y_um\n0,0\n\n3,4\n").tolist() == [[0, 0], [3, 4]]  # type: ignore[union-attr]
    # A robot column names several shapes: never the one-shape fast path.
    two = "robot,x_um,y_um\n1,0,0\n2,5,5\n1,1,0\n2,6,5\n"
    assert csv_shapes._plain_shape(two) is None
    assert list(shapes_from_text(two)) == ["1", "2"]
