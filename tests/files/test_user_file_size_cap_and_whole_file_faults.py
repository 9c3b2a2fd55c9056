"""The size cap on a user's file (``$MFCR_MAX_INPUT_MB``) at its exact edge, and the typed
parts of each whole-file fault: ``field`` is "" (the whole file, no line), which the sweep's
study report records per failing variant."""

from __future__ import annotations

import errno
from pathlib import Path

import pytest

from sim_core.errors import InputError
from sim_core.files.userfile import MAX_INPUT_ENV, max_input_bytes, read_user_text

KIND = "a scene file (JSON)"


@pytest.mark.parametrize(
    ("value", "expected"),
    [(None, 1e8), ("1", 1e6), ("0.5", 5e5), ("2e-5", 20.0), ("0", 1e8), ("-3", 1e8), ("lots", 1e8)],
)
def test_the_cap_in_bytes_from_the_environment(monkeypatch, value, expected) -> None:
    if value is None:
        monkeypatch.delenv(MAX_INPUT_ENV, raising=False)
    else:
        monkeypatch.setenv(MAX_INPUT_ENV, value)
    assert max_input_bytes() == expected


def test_a_file_of_exactly_the_cap_is_read_and_one_byte_more_is_refused(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv(MAX_INPUT_ENV, "1e-5")  # 10 bytes
    path = tmp_path / "s.json"
    path.write_text("0123456789")
    assert read_user_text(path, KIND) == "0123456789"
    path.write_text("0123456789a")
    with pytest.raises(InputError) as info:
        read_user_text(path, KIND)
    assert str(info.value) == (
        f"{path}: a file of 0.0 MB; expected {KIND} of at most 1e-05 MB "
        "(raise the cap with main.py --max-input-mb N or $MFCR_MAX_INPUT_MB)"
    )
    assert (info.value.where, info.value.field) == (str(path), "")


def test_the_refusal_states_the_size_and_the_cap_in_mb(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv(MAX_INPUT_ENV, "1")
    path = tmp_path / "big.json"
    path.write_bytes(b" " * 1_050_000)  # 1.05 MB: "1.1" to one decimal
    with pytest.raises(InputError) as info:
        read_user_text(path, KIND)
    assert str(info.value).startswith(f"{path}: a file of 1.1 MB; expected {KIND} of at most 1 MB (")


def test_a_missing_file_is_missing_whatever_the_cap(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv(MAX_INPUT_ENV, "5e-7")  # half a byte: even an empty file is not over it
    with pytest.raises(InputError) as info:
        read_user_text(tmp_path / "none.json", KIND)
    assert str(info.value) == f"{tmp_path / 'none.json'}: file not found"
    (tmp_path / "empty.json").write_bytes(b"")
    assert read_user_text(tmp_path / "empty.json", KIND) == ""


def test_each_whole_file_fault_has_no_field(tmp_path, monkeypatch) -> None:
    utf16 = tmp_path / "utf16.json"
    utf16.write_bytes("{}".encode("utf-16"))
    binary = tmp_path / "image.json"
    binary.write_bytes(b"\x89PNG\x00")
    locked = tmp_path / "locked.json"
    locked.write_text("{}")
    faults = {tmp_path / "missing.json": "file not found", tmp_path: f"expected {KIND}, found a folder"}
    faults[utf16] = f"expected {KIND} as UTF-8 text, found UTF-16: save it as UTF-8"
    faults[binary] = f"expected {KIND} as UTF-8 text, found binary data"
    for path, expected in faults.items():
        with pytest.raises(InputError) as info:
            read_user_text(path, KIND)
        assert (info.value.where, info.value.field, info.value.expected) == (str(path), "", expected)

    def refuse(self: Path) -> bytes:
        raise PermissionError(errno.EACCES, "Permission denied")

    monkeypatch.setattr(Path, "read_bytes", refuse)
    with pytest.raises(InputError) as info:
        read_user_text(locked, KIND)
    assert (info.value.field, info.value.expected) == ("", "cannot read: Permission denied")
