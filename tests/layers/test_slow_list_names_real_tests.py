"""The fast tier's list of long tests (tests/slow_tests.txt) names tests that exist, and the
conftest marks exactly those ``slow``: a renamed test must not slip back into the fast tier
unnoticed, nor a stale line hide nothing."""

from __future__ import annotations

import re

import pytest

from tests.conftest import ROOT, SLOW_LIST


def listed() -> list[str]:
    lines = SLOW_LIST.read_text(encoding="utf-8").splitlines()
    return [line.strip() for line in lines if line.strip() and not line.startswith("#")]


def test_every_listed_test_exists() -> None:
    missing = []
    for node in listed():
        path, _, name = node.partition("::")
        function = name.split("[")[0].split("::")[-1]
        file = ROOT / path
        if not file.is_file() or not re.search(rf"^\s*def {re.escape(function)}\(", file.read_text(), re.M):
            missing.append(node)
    assert missing == [], f"{SLOW_LIST.name} names tests that do not exist: {missing}"


def test_the_list_is_sorted_and_has_no_repeats() -> None:
    nodes = listed()
    assert nodes == sorted(set(nodes))


def test_a_listed_test_is_marked_slow(request: pytest.FixtureRequest) -> None:
    # One listed test, looked up in this session's collected items when it was collected.
    node = listed()[0]
    items = {item.nodeid: item for item in request.session.items}
    if node not in items:
        pytest.skip("the listed test is not collected in this run (another selection)")
    assert items[node].get_closest_marker("slow") is not None
    assert request.node.get_closest_marker("slow") is None  # this one is not listed
