"""The shared CSV row helpers at their edges: indented comments, the header hint, long cells."""

from __future__ import annotations

import pytest

from sim_core.errors import InputError
from sim_core.files.csv_rows import column_index, data_rows, number
from sim_core.files.csv_shapes import shapes_from_text
from tests.builders import message as refusal


def message(text: str) -> str:
    return refusal(shapes_from_text, text, "t.csv")


def test_comment_lines_may_be_indented_and_text_without_a_name_is_csv() -> None:
    assert data_rows("a,b\n   # indented comment\n\t#tab\n1,2\n") == [(1, ["a", "b"]), (4, ["1", "2"])]
    with pytest.raises(InputError) as info:
        data_rows('"' + "9" * 140_000 + '"\n')
    assert str(info.value) == "<csv>: line 1: expected CSV text: field larger than field limit (131072)"


def test_a_one_column_header_gets_the_separator_hint_only_with_a_separator_in_it() -> None:
    assert message("x_um\n0\n1\n") == (
        "t.csv: line 1 (header): expected columns x_um, y_um (optional: robot) in any order, others "
        "allowed; missing y_um; found 'x_um'"
    )
    assert message("x_um\ty_um\n0\t0\n").endswith("found 'x_um\\ty_um' (columns must be separated by commas)")
    with pytest.raises(InputError) as info:
        column_index("f", 2, ["a"], ("a", "b"), optional=("c", "d"))
    assert str(info.value) == (
        "f: line 2 (header): expected columns a, b (optional: c, d) in any order, others allowed; "
        "missing b; found 'a'"
    )


def test_a_number_too_long_is_shown_by_its_first_30_characters() -> None:
    many = "1" * 400  # plain decimal digits, but 1.1e399 does not fit a float: infinite
    with pytest.raises(InputError) as info:
        number("f", 3, "x_um", [many], 0)
    assert str(info.value) == f"f: line 3, column x_um: expected a finite number, got '{'1' * 30}'"
    with pytest.raises(InputError) as info:
        number("f", 3, "x_um", ["2" * 40], 0)
    assert str(info.value) == f"f: line 3, column x_um: expected a value within +-1e+09 um, got '{'2' * 30}'"
