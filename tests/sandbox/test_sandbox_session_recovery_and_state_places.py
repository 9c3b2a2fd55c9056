"""The sandbox's own files: where the session, its recovery file and the state file go."""

from __future__ import annotations

import datetime as dt
from pathlib import Path

from sandbox.files import default_save_path, read_state, recovery_path, screenshot_path, write_state


def test_session_and_recovery_names(tmp_path: Path) -> None:
    assert default_save_path(Path("/a/fig2a.json"), cwd=tmp_path) == tmp_path / "fig2a.session.json"
    # A saved session is saved over itself, not as fig2a.session.session.json.
    assert default_save_path(Path("/a/fig2a.session.json"), cwd=tmp_path) == Path("/a/fig2a.session.json")
    assert recovery_path(Path("/a/mine.session.json")) == Path("/a/mine.recovery.json")
    assert recovery_path(Path("/a/mine.json")) == Path("/a/mine.recovery.json")


def test_state_file_round_trip_in_a_new_folder(tmp_path: Path) -> None:
    path = tmp_path / "config" / "mfcr-shape" / "state.json"
    write_state(path, {"scene": "fig2a.json", "help_seen": True})
    assert path.read_text(encoding="utf-8") == '{\n  "scene": "fig2a.json",\n  "help_seen": true\n}\n'
    assert read_state(path) == {"scene": "fig2a.json", "help_seen": True}
    write_state(path, {"scene": "µ.json"})
    assert read_state(path) == {"scene": "µ.json"}  # UTF-8 both ways


def test_a_missing_broken_or_odd_state_file_is_an_empty_state(tmp_path: Path) -> None:
    assert read_state(tmp_path / "none.json") == {}
    broken = tmp_path / "broken.json"
    broken.write_text("{not json")
    assert read_state(broken) == {}
    listed = tmp_path / "list.json"
    listed.write_text("[1, 2]")
    assert read_state(listed) == {}
    latin = tmp_path / "latin.json"
    latin.write_bytes('{"scene": "\u00b5"}'.encode("latin-1"))
    assert read_state(latin) == {}


def test_screenshots_never_overwrite(tmp_path: Path) -> None:
    now = dt.datetime(2026, 12, 15, 1, 2, 3)
    first = screenshot_path(tmp_path, "fig2a", now)
    assert first.name == "fig2a-20261215-010203.png"
    first.write_bytes(b"png")
    second = screenshot_path(tmp_path, "fig2a", now)
    assert second.name == "fig2a-20261215-010203-2.png"
    second.write_bytes(b"png")
    assert screenshot_path(tmp_path, "fig2a", now).name == "fig2a-20261215-010203-3.png"


def test_the_state_file_location(monkeypatch, tmp_path: Path) -> None:
    from sandbox.files import default_state_file

    monkeypatch.setenv("MFCR_SANDBOX_STATE", str(tmp_path / "mine.json"))
    assert default_state_file() == tmp_path / "mine.json"
    monkeypatch.delenv("MFCR_SANDBOX_STATE")
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "xdg"))
    if __import__("os").name != "nt":
        assert default_state_file() == tmp_path / "xdg" / "mfcr-shape" / "sandbox-state.json"
        monkeypatch.delenv("XDG_CONFIG_HOME")
        monkeypatch.setenv("HOME", str(tmp_path / "home"))
        assert default_state_file() == tmp_path / "home" / ".config" / "mfcr-shape" / "sandbox-state.json"
