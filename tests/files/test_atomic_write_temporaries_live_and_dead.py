"""Temporary files of atomic writes: a live writer's is never taken by a second writer of the
same file, a dead writer's is removed once it is DEAD_TEMP_AGE_S old (at that exact age), and
an error during the write names the file the user asked for, not the temporary one."""

from __future__ import annotations

import errno
import os
import types
from pathlib import Path

import pytest

from sim_core.files import atomic
from sim_core.files.atomic import DEAD_TEMP_AGE_S, atomic_write_text, atomic_write_with

pytestmark = pytest.mark.skipif(atomic.fcntl is None, reason="flock (POSIX)")


def test_a_second_writer_of_the_same_file_leaves_the_first_ones_temporary_file(tmp_path: Path) -> None:
    target = tmp_path / "s.json"

    def slow_writer(tmp: str) -> None:
        Path(tmp).write_text("first\n")
        os.utime(tmp, (1.0, 1.0))  # looks long dead by its age, but its writer holds the lock
        atomic_write_text(target, "second\n")  # another writer of the same file meanwhile

    atomic_write_with(target, slow_writer)
    assert target.read_text() == "first\n"  # the first writer finished: its file was not removed
    assert [p.name for p in tmp_path.iterdir()] == ["s.json"]


def test_a_dead_writers_file_is_removed_from_exactly_its_age_limit(tmp_path: Path, monkeypatch) -> None:
    now = 1_000_000.0
    monkeypatch.setattr(atomic, "time", types.SimpleNamespace(time=lambda: now))
    dead = tmp_path / ".s.abcd1234.tmp.json"
    young = tmp_path / ".s.young123.tmp.json"
    other = tmp_path / ".t.abcd1234.tmp.json"  # another file's temporary: not ours to judge
    for path, age in ((dead, DEAD_TEMP_AGE_S), (young, DEAD_TEMP_AGE_S - 0.25), (other, 60.0)):
        path.write_text("{")
        os.utime(path, (now - age, now - age))
    atomic_write_text(tmp_path / "s.json", "{}\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([young.name, other.name, "s.json"])


def test_a_write_error_names_the_target(tmp_path: Path) -> None:
    target = tmp_path / "result.json"

    def full_disk(tmp: str) -> None:
        raise OSError(errno.ENOSPC, "No space left on device", tmp)

    with pytest.raises(OSError) as info:
        atomic_write_with(target, full_disk)
    assert info.value.filename == str(target) and info.value.errno == errno.ENOSPC
    assert list(tmp_path.iterdir()) == []

    def unnamed(tmp: str) -> None:
        raise OSError(errno.EIO, "Input/output error")

    with pytest.raises(OSError) as info:
        atomic_write_with(target, unnamed)
    assert info.value.filename == str(target)

    elsewhere = str(tmp_path / "font.ttf")

    def other_file(tmp: str) -> None:
        raise FileNotFoundError(errno.ENOENT, "No such file or directory", elsewhere)

    with pytest.raises(OSError) as info:
        atomic_write_with(target, other_file)
    assert info.value.filename == elsewhere  # a file the writer itself needed keeps its name
