"""A tracker's CSV export read in process: the values, and every rejection's whole line.

The command-line tests (tests/commands/test_import_track_command.py) run ``main.py import-track`` in a
subprocess; these call :func:`parse_track` itself. A valid file is read by a
vectorised pass and a file with a problem by the row-by-row reader, which names
the first bad cell: each case below must give the same answer whichever path reads it.
"""

from __future__ import annotations

import pytest

from sim_core.errors import InputError
from sim_core.files.track_csv import Track, parse_track, read_track
from tests.builders import message as refusal

HINT = " (ASCII decimal or exponent notation: 12.5, 1.25e1)"


def message(text: str) -> str:
    return refusal(parse_track, text, "t.csv")


def test_a_tracker_export_with_extra_columns_in_any_order() -> None:
    text = (
        "frame, Y_um ,quality,time_s, x_um\n0,2,0.9,0,1\n# paused\n\n1,3.5,0.8,0.25,-1e9\n2,4,0.7,1e9,1e9\n"
    )
    assert parse_track(text) == Track(
        time_s=(0.0, 0.25, 1e9),
        xy_um=((1.0, 2.0), (-1e9, 3.5), (1e9, 4.0)),
        lines=(2, 5, 6),
    )


@pytest.mark.parametrize("rows", [2, 3, 70])
def test_every_row_is_read_exactly(rows: int) -> None:
    body = "".join(f"{k * 0.5},{k}, -{k}.25 \n" for k in range(rows))
    track = parse_track("time_s,x_um,y_um\n" + body)
    assert track.time_s == tuple(k * 0.5 for k in range(rows))
    assert track.xy_um == tuple((float(k), -k - 0.25) for k in range(rows))
    assert track.lines == tuple(range(2, rows + 2))
    assert all(type(v) is float for v in track.time_s)
    assert all(type(v) is float for p in track.xy_um for v in p)


def test_read_track_reads_the_file(tmp_path) -> None:
    path = tmp_path / "track.csv"
    path.write_text("time_s,x_um,y_um\n0,1,2\n1,3,4\n")
    assert read_track(path) == Track((0.0, 1.0), ((1.0, 2.0), (3.0, 4.0)), (2, 3))
    with pytest.raises(InputError) as info:
        read_track(tmp_path / "none.csv")
    assert str(info.value) == f"{tmp_path / 'none.csv'}: file not found"


CASES = [
    ("empty", "", "t.csv: line 1: expected a header row time_s,x_um,y_um, found an empty file"),
    (
        "only-comments",
        "# a\n\n",
        "t.csv: line 1: expected a header row time_s,x_um,y_um, found an empty file",
    ),
    (
        "missing-column",
        "time_s,x_um,quality\n0,1,2\n1,2,3\n",
        "t.csv: line 1 (header): expected columns time_s, x_um, y_um in any order, others allowed; "
        "missing y_um; found 'time_s,x_um,quality'",
    ),
    (
        "header-only",
        "time_s,x_um,y_um\n",
        "t.csv: rows: expected at least 2 tracked rows after the header, got 0",
    ),
    (
        "one-row",
        "time_s,x_um,y_um\n0,1,2\n",
        "t.csv: rows: expected at least 2 tracked rows after the header, got 1",
    ),
    (
        "text",
        "time_s,x_um,y_um\n0,1,2\n0.1,abc,3\n",
        f"t.csv: line 3, column x_um: expected a number, got 'abc'{HINT}",
    ),
    (
        "underscore-digits",
        "time_s,x_um,y_um\n0,1,2\n0.1,1_000,3\n",
        f"t.csv: line 3, column x_um: expected a number, got '1_000'{HINT}",
    ),
    (
        "full-width-digit",
        "time_s,x_um,y_um\n0,1,2\n0.1,2,\uff13\n",
        f"t.csv: line 3, column y_um: expected a number, got '\uff13'{HINT}",
    ),
    (
        "short-row",
        "time_s,x_um,y_um\n0,1,2\n1,2\n",
        "t.csv: line 3, column y_um: expected a number, found an empty field",
    ),
    (
        "empty-cell",
        "time_s,x_um,y_um\n0,1,2\n ,2,3\n",
        "t.csv: line 3, column time_s: expected a number, found an empty field",
    ),
    (
        "nan-y",
        "time_s,x_um,y_um\n0,1,2\n0.1,2,nan\n",
        "t.csv: line 3, column y_um: expected a finite number, got 'nan'",
    ),
    (
        "nan-time",
        "time_s,x_um,y_um\n0,1,2\nNaN,2,3\n",
        "t.csv: line 3, column time_s: expected a finite number, got 'NaN'",
    ),
    (
        "inf-x",
        "time_s,x_um,y_um\n0,1,2\n1,-Infinity,3\n",
        "t.csv: line 3, column x_um: expected a finite number, got '-Infinity'",
    ),
    (
        "huge-x",
        "time_s,x_um,y_um\n0,1,2\n0.1,1.0000001e9,3\n",
        "t.csv: line 3, column x_um: expected a value within +-1e+09 um, got '1.0000001e9'",
    ),
    (
        "huge-y",
        "time_s,x_um,y_um\n0,1,2\n0.1,1,-2e9\n",
        "t.csv: line 3, column y_um: expected a value within +-1e+09 um, got '-2e9'",
    ),
    (
        "huge-time",
        "time_s,x_um,y_um\n0,1,2\n1.0000001e9,2,3\n",
        "t.csv: line 3, column time_s: expected a value within +-1e+09 s, got '1.0000001e9'",
    ),
    (
        "time-repeated",
        "time_s,x_um,y_um\n0,1,2\n0.1,2,3\n0.1,3,4\n",
        "t.csv: line 4, column time_s: expected time to increase: got 0.1 after 0.1 (line 3)",
    ),
    (
        "time-back-across-comments",
        "time_s,x_um,y_um\n0,1,2\n# c\n\n0.5,2,3\n0.25,3,4\n",
        "t.csv: line 6, column time_s: expected time to increase: got 0.25 after 0.5 (line 5)",
    ),
    (
        # every cell of the row fails: the first column's is named
        "all-cells-text",
        "time_s,x_um,y_um\n0,1,2\na,b,c\n",
        f"t.csv: line 3, column time_s: expected a number, got 'a'{HINT}",
    ),
    (
        # a quoted cell holding a line break (the row ends on file line 4)
        "line-break-in-a-cell",
        'time_s,x_um,y_um\n0,1,2\n"1\n2",3,4\n',
        f"t.csv: line 4, column time_s: expected a number, got '1\\n2'{HINT}",
    ),
    (
        # line breaks in a cell of every column (the row ends on file line 6)
        "line-breaks-in-every-cell",
        'time_s,x_um,y_um\n0,1,2\n"1\n2","3\n4","5\n6"\n',
        f"t.csv: line 6, column time_s: expected a number, got '1\\n2'{HINT}",
    ),
    (
        "unclosed-quote",
        'time_s,x_um,y_um\n0,1,2\n"' + "9" * 140_000 + ",0,0\n",
        "t.csv: line 3: expected CSV text: field larger than field limit (131072)",
    ),
]


@pytest.mark.parametrize(("text", "expected"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_every_bad_track_gives_its_one_line(text: str, expected: str) -> None:
    assert message(text) == expected


@pytest.mark.parametrize(
    ("cell", "column", "expected"),
    [
        ("time", "time_s", "expected time to increase: got 29.0 after 29.5 (line 61)"),
        ("x", "x_um", "expected a value within +-1e+09 um, got '3e9'"),
        ("y", "y_um", "expected a finite number, got 'inf'"),
    ],
)
def test_a_problem_deep_in_a_long_track_is_named_at_its_line(cell: str, column: str, expected: str) -> None:
    rows = [[f"{k * 0.5}", f"{k}", "0"] for k in range(70)]
    rows[60] = {"time": ["29.0", "60", "0"], "x": ["30.0", "3e9", "0"], "y": ["30.0", "60", "inf"]}[cell]
    text = "time_s,x_um,y_um\n" + "".join(",".join(r) + "\n" for r in rows)
    assert message(text) == f"t.csv: line 62, column {column}: {expected}"


VALID = [
    "time_s,x_um,y_um\n0,1,2\n1,3,4\n",
    "frame, Y_um ,quality,time_s, x_um\n0,2,0.9,0,1\n# paused\n\n1,3.5,0.8,0.25,-1e9\n2,4,0.7,1e9,1e9\n",
    "time_s,x_um,y_um\n" + "".join(f"{k / 8!r},{k * 1.5!r},-{k}\n" for k in range(100)),
    "time_s,x_um,y_um\n.5,+1.,1E2\n5.,-.25,2e-3\n",
]


@pytest.mark.parametrize("text", VALID, ids=["two-rows", "tracker-export", "100-rows", "number-forms"])
def test_the_row_by_row_reader_gives_the_same_track(text: str, monkeypatch) -> None:
    import sim_core.files.track_csv as track_csv

    fast = parse_track(text)
    monkeypatch.setattr(track_csv, "_plain_track", lambda rows, col: None)
    assert parse_track(text) == fast
