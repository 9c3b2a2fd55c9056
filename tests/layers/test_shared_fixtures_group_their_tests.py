"""Tests sharing a module-scoped fixture of their own file form one xdist group (one worker
under ``-n 2 --dist loadgroup``), so the fixture is built once per run; other tests, including
those using only the conftest's session fixtures, stay ungrouped and spread over the workers."""

from __future__ import annotations

import pytest

from tests.conftest import module_fixture_group

THIS_FILE = "tests/layers/test_shared_fixtures_group_their_tests.py"


@pytest.fixture(scope="module")
def shared() -> int:
    return 1


@pytest.fixture
def per_test(shared: int) -> int:
    return shared + 1


def test_a_test_using_a_module_fixture_of_its_file_is_grouped_by_file(
    request: pytest.FixtureRequest, shared: int
) -> None:
    assert module_fixture_group(request.node) == THIS_FILE
    assert request.node.get_closest_marker("xdist_group").args == (THIS_FILE,)


def test_a_module_fixture_reached_through_another_fixture_groups_too(
    request: pytest.FixtureRequest, per_test: int
) -> None:
    assert module_fixture_group(request.node) == THIS_FILE


def test_a_test_with_only_session_and_function_fixtures_is_not_grouped(
    request: pytest.FixtureRequest, tmp_path: object
) -> None:
    assert module_fixture_group(request.node) is None
    assert request.node.get_closest_marker("xdist_group") is None
