"""The warm-up run before pytest-xdist's workers start (tests/kernel_warm_up.py) knows every file
whose functions numba compiles, and its quick look at the cache says "warm" only when each of
them has a cache index no older than itself: a new kernel file left off the list, or a kernel
edited after its cache was written, would send both workers of a fresh clone to compile it."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

from tests.kernel_warm_up import KERNEL_FILES, ROOT, cache_looks_warm, main

JIT_DECORATOR = re.compile(r"^@(\w+\.)?_jit(_depending)?\b", re.MULTILINE)


def test_every_file_with_a_compiled_function_is_warmed() -> None:
    compiled = {
        p.relative_to(ROOT).as_posix()
        for p in (ROOT / "sim_core").rglob("*.py")
        if JIT_DECORATOR.search(p.read_text(encoding="utf-8"))
    }
    assert compiled == set(KERNEL_FILES)


def fake_tree(tmp_path: Path) -> Path:
    """Every kernel file of :data:`KERNEL_FILES` with one cache index, both stamped at t = 1000 s."""
    for name in KERNEL_FILES:
        source = tmp_path / name
        source.parent.joinpath("__pycache__").mkdir(parents=True, exist_ok=True)
        source.write_text("", encoding="utf-8")
        index = source.parent / "__pycache__" / f"{source.stem}.f-1.py311.nbi"
        index.write_bytes(b"")
        os.utime(source, (1000, 1000))
        os.utime(index, (1000, 1000))
    return tmp_path


def test_the_cache_looks_warm_only_with_an_index_per_kernel_no_older_than_its_source(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    root = fake_tree(tmp_path)
    assert cache_looks_warm(root)  # index and source written in the same second: warm
    last = root / KERNEL_FILES[-1]
    os.utime(last, (1001, 1001))  # the kernel edited a second after its cache
    assert not cache_looks_warm(root)
    os.utime(last, (1000, 1000))
    next((last.parent / "__pycache__").glob("*.nbi")).unlink()  # a kernel never compiled
    assert not cache_looks_warm(root)


def test_a_cache_folder_of_the_users_own_is_always_warmed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert not cache_looks_warm(fake_tree(tmp_path))


def test_an_unknown_group_is_refused_with_the_usage(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["rod"]) == 2
    assert main([]) == 2
    assert "usage: python -m tests.kernel_warm_up {readings,batches-and-rod}" in capsys.readouterr().err
