"""Where user files are looked for and what their errors name: the sandbox's state file on
Windows, a target name versus a path, and the path in a CSV reader's messages (in process)."""

from __future__ import annotations

import types
from pathlib import Path

import pytest

from sandbox import files
from sim_core.errors import InputError
from sim_core.files.csv_shapes import read_shapes, shapes_from_text
from sim_core.files.targets import resolve_target_path
from sim_core.files.track_csv import parse_track, read_track


def windows(monkeypatch: pytest.MonkeyPatch, environ: dict[str, str]) -> None:
    """Make sandbox.files see Windows (os.name "nt") and ``environ``; paths stay this system's."""
    monkeypatch.setattr(files, "os", types.SimpleNamespace(name="nt", environ=environ))


def test_the_state_file_on_windows_is_under_appdata(monkeypatch, tmp_path: Path) -> None:
    windows(monkeypatch, {"APPDATA": str(tmp_path / "Roaming"), "XDG_CONFIG_HOME": str(tmp_path / "xdg")})
    assert files.default_state_file() == tmp_path / "Roaming" / "mfcr-shape" / "sandbox-state.json"


def test_the_state_file_on_windows_without_appdata_is_under_home(monkeypatch, tmp_path: Path) -> None:
    monkeypatch.setattr(Path, "home", classmethod(lambda cls: tmp_path / "user"))
    windows(monkeypatch, {"XDG_CONFIG_HOME": str(tmp_path / "xdg")})
    assert files.default_state_file() == tmp_path / "user" / "mfcr-shape" / "sandbox-state.json"
    windows(monkeypatch, {"MFCR_SANDBOX_STATE": str(tmp_path / "mine.json")})
    assert files.default_state_file() == tmp_path / "mine.json"


def test_a_target_with_a_folder_in_it_is_a_path_not_an_asset_name(tmp_path, monkeypatch) -> None:
    # "../targets/P" from the assets' targets folder would be P.csv itself; given by a user it is a
    # path relative to the working folder, where there is no such file.
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputError) as info:
        resolve_target_path("../targets/P")
    expected = "command line: --target: '../targets/P': file not found; expected a CSV file or one of K, P, U"
    assert str(info.value) == expected


def test_csv_readers_name_the_file_they_read(tmp_path) -> None:
    shape = tmp_path / "shape.csv"
    shape.write_text("x_um,y_um\n0,0\n1,abc\n")
    with pytest.raises(InputError) as info:
        read_shapes(shape)
    assert str(info.value) == (
        f"{shape}: line 3, column y_um: expected a number, got 'abc' "
        "(ASCII decimal or exponent notation: 12.5, 1.25e1)"
    )
    track = tmp_path / "track.csv"
    track.write_text("time_s,x_um,y_um\n0,1,2\n")
    with pytest.raises(InputError) as info:
        read_track(track)
    assert str(info.value) == f"{track}: rows: expected at least 2 tracked rows after the header, got 1"


def test_csv_readers_say_what_file_they_expected(tmp_path) -> None:
    with pytest.raises(InputError) as info:
        read_shapes(tmp_path)
    assert str(info.value) == f"{tmp_path}: expected a CSV file (header x_um,y_um), found a folder"
    with pytest.raises(InputError) as info:
        read_track(tmp_path)
    assert str(info.value) == f"{tmp_path}: expected a CSV file, found a folder"


def test_text_without_a_file_name_is_named_by_its_kind() -> None:
    with pytest.raises(InputError) as info:
        shapes_from_text("")
    assert str(info.value) == "<csv>: empty file; expected a header x_um,y_um and at least 2 rows"
    assert (info.value.where, info.value.field) == ("<csv>", "")  # the whole file, no line
    with pytest.raises(InputError) as info:
        parse_track("")
    assert str(info.value) == "<track>: line 1: expected a header row time_s,x_um,y_um, found an empty file"
