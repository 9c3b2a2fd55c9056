"""The umask that new files' modes come from, read without changing it where Linux tells it,
and by set-and-restore where it does not (a missing or odd /proc/self/status)."""

from __future__ import annotations

import io
import os

import pytest

from sim_core.files import atomic


def real_umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
def test_the_umask_is_read_from_proc(mask: int) -> None:
    old = os.umask(mask)
    try:
        assert atomic._read_umask() == mask
        assert os.umask(mask) == mask  # and it was not changed on the way
    finally:
        os.umask(old)


@pytest.mark.parametrize(
    "status",
    [None, "Name:\tpython\nState:\tR\n", "Umask:\n", "Umask:\tzz\n"],
    ids=["no-proc", "no-umask-line", "no-value", "not-octal"],
)
def test_without_a_readable_umask_line_it_is_set_and_restored(monkeypatch, status) -> None:
    def fake_open(path, *args, **kwargs):
        assert path == "/proc/self/status"
        if status is None:
            raise FileNotFoundError(path)
        return io.StringIO(status)

    monkeypatch.setattr(atomic, "open", fake_open, raising=False)
    old = os.umask(0o027)
    try:
        assert atomic._read_umask() == 0o027
        assert real_umask() == 0o027  # restored
    finally:
        os.umask(old)


def test_a_status_with_the_umask_line_later_is_read(monkeypatch) -> None:
    monkeypatch.setattr(
        atomic, "open", lambda *a, **k: io.StringIO("Name:\tx\nUmask:\t0007\nState:\tR\n"), raising=False
    )
    assert atomic._read_umask() == 0o007
