"""The crash and signal harnesses' choice of steps (tests.builders.steps_to_hit): every edge of a
command's file-system calls is hit, and only repeats of an edge are sampled."""

from __future__ import annotations

from tests.builders import steps_to_hit

SWAP = [
    "mkdir /w",  # 1
    "mkdir /w/new",
    "open /w/new/.a.k2j4.tmp.csv",  # 3: the first output file
    "fsync 5",
    "replace /w/new/.a.k2j4.tmp.csv",
    "open /w/new/.b.p9q1.tmp.csv",  # 6: a middle one
    "fsync 5",
    "replace /w/new/.b.p9q1.tmp.csv",
    "open /w/new/.c.z8x7.tmp.png",  # 9: the last one
    "fsync 5",
    "replace /w/new/.c.z8x7.tmp.png",
    "open /w/new/..mfcr-outputs.r5t6.tmp.json",  # 12: the manifest
    "fsync 5",
    "replace /w/new/..mfcr-outputs.r5t6.tmp.json",
    "open /w/.journal.m3n4.tmp",  # 15: the journal
    "fsync 5",
    "replace /w/.journal.m3n4.tmp",
    "fsync 4",  # 18: the folder's entries
    "exchange /w/new",
    "unlink journal",  # 20: the cleanup's first unlink
    "unlink a.csv",
    "unlink b.csv",
    "unlink c.png",  # 23: its last
    "rmdir /w/new",
    "rmdir /w",  # 25
]
REPEATS = {7, 8, 21, 22}
"""Worked out by hand: the middle output file's fsync and replace, the cleanup's middle unlinks."""


def test_every_edge_is_hit_and_one_third_of_the_repeats() -> None:
    hit = steps_to_hit(SWAP)
    assert set(range(1, 26)) - REPEATS <= set(hit)
    assert len(set(hit) & REPEATS) == 1  # round(4 / 3)
    assert hit == sorted(set(hit))
    assert steps_to_hit(SWAP) == hit  # seeded: the same steps every run


def test_a_lone_file_and_a_short_cleanup_are_hit_at_every_step() -> None:
    lone = ["open /d/.track.a1b2.tmp.csv", "fsync 3", "replace /d/.track.a1b2.tmp.csv"]
    assert steps_to_hit(lone) == [1, 2, 3]
    two_unlinks = ["mkdir /w", "unlink x", "unlink y", "rmdir /w"]
    assert steps_to_hit(two_unlinks) == [1, 2, 3, 4]
