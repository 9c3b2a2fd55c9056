"""The size cap on a user's file (``max_mb``, from ``--max-input-mb``) at its exact edge, and the typed
parts of each whole-file fault: ``field`` is "" (the whole file, no line), which the sweep's
study report records per failing variant."""

from __future__ import annotations

import errno
import os

import pytest

from sim_core.errors import InputError
from sim_core.files.userfile import MAX_INPUT_MB, read_user_text

KIND = "a scene file (JSON)"


def test_the_default_cap_is_100_mb(tmp_path) -> None:
    path = tmp_path / "s.json"
    path.write_bytes(b" " * 1000)
    with open(path, "r+b") as fh:
        fh.truncate(100_000_001)  # sparse: one byte over 100 MB
    with pytest.raises(InputError, match=r"a file of 100\.0 MB; expected .* of at most 100 MB"):
        read_user_text(path, KIND)
    assert MAX_INPUT_MB == 100.0


def test_a_file_of_exactly_the_cap_is_read_and_one_byte_more_is_refused(tmp_path) -> None:
    cap = 1e-5  # 10 bytes
    path = tmp_path / "s.json"
    path.write_text("0123456789")
    assert read_user_text(path, KIND, cap) == "0123456789"
    path.write_text("0123456789a")
    with pytest.raises(InputError) as info:
        read_user_text(path, KIND, cap)
    assert str(info.value) == (
        f"{path}: a file of 0.0 MB; expected {KIND} of at most 1e-05 MB "
        "(raise the cap with main.py --max-input-mb N)"
    )
    assert (info.value.where, info.value.field) == (str(path), "")


def test_the_refusal_states_the_size_and_the_cap_in_mb(tmp_path) -> None:
    path = tmp_path / "big.json"
    path.write_bytes(b" " * 1_050_000)  # 1.05 MB: "1.1" to one decimal
    with pytest.raises(InputError) as info:
        read_user_text(path, KIND, 1.0)
    assert str(info.value).startswith(f"{path}: a file of 1.1 MB; expected {KIND} of at most 1 MB (")


def test_a_missing_file_is_missing_whatever_the_cap(tmp_path) -> None:
    cap = 5e-7  # half a byte: even an empty file is not over it
    with pytest.raises(InputError) as info:
        read_user_text(tmp_path / "none.json", KIND, cap)
    assert str(info.value) == f"{tmp_path / 'none.json'}: file not found"
    (tmp_path / "empty.json").write_bytes(b"")
    assert read_user_text(tmp_path / "empty.json", KIND, cap) == ""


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

    real_open = os.open

    def refuse(path, flags, *args):  # as root a chmod would not stop the read: inject it
        if str(path) == str(locked):
            raise PermissionError(errno.EACCES, "Permission denied")
        return real_open(path, flags, *args)

    monkeypatch.setattr(os, "open", refuse)
    with pytest.raises(InputError) as info:
        read_user_text(locked, KIND)
    assert (info.value.field, info.value.expected) == ("", "cannot read: Permission denied")
