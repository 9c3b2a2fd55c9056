"""Reading a user's file: each way it can be wrong is one line naming the file and the fault."""

from __future__ import annotations

import errno
import os
from pathlib import Path

import pytest

from sim_core.files.userfile import read_user_text
from tests.builders import message as refusal

KIND = "a scene file (JSON)"


def message(path: Path) -> str:
    return refusal(read_user_text, path, KIND)


def test_text_is_read_as_utf8_without_a_byte_order_mark(tmp_path: Path) -> None:
    path = tmp_path / "s.json"
    path.write_bytes(b'\xef\xbb\xbf{"name": "\xc2\xb5"}\r\n')
    assert read_user_text(path, KIND) == '{"name": "µ"}\r\n'


def test_every_fault_is_one_line_naming_the_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    missing = tmp_path / "missing.json"
    assert message(missing) == f"{missing}: file not found"
    assert message(tmp_path) == f"{tmp_path}: expected {KIND}, found a folder"
    utf16 = tmp_path / "utf16.json"
    utf16.write_bytes("{}".encode("utf-16"))
    assert message(utf16) == f"{utf16}: expected {KIND} as UTF-8 text, found UTF-16: save it as UTF-8"
    big_endian = tmp_path / "utf16be.json"
    big_endian.write_bytes(b"\xfe\xff" + "{}".encode("utf-16-be"))
    assert (
        message(big_endian) == f"{big_endian}: expected {KIND} as UTF-8 text, found UTF-16: save it as UTF-8"
    )
    binary = tmp_path / "image.json"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00")
    assert message(binary) == f"{binary}: expected {KIND} as UTF-8 text, found binary data"
    latin = tmp_path / "latin.json"
    latin.write_bytes(b'{\n"a": 1,\n"name": "\xb5m"}')
    assert message(latin) == (
        f"{latin}: line 3: expected {KIND} as UTF-8 text, found a byte that is not UTF-8 "
        "(another encoding, such as Latin-1?): save it as UTF-8"
    )
    locked = tmp_path / "locked.json"
    locked.write_text("{}")

    real_open = os.open

    def refuse(path, flags, *args):  # as root a chmod would not stop the read: inject it
        if str(path) == str(locked):
            raise PermissionError(errno.EACCES, "Permission denied")
        return real_open(path, flags, *args)

    monkeypatch.setattr(os, "open", refuse)
    assert message(locked) == f"{locked}: cannot read: Permission denied"
