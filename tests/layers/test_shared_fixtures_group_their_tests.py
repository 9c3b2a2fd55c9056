"""Tests sharing a module-scoped fixture of their own file form one xdist group (one worker
under ``-n 2 --dist loadgroup``), so the fixture is built once per run; other tests, including
those using only the conftest's session fixtures, stay ungrouped and spread over the workers.
``-n`` alone picks that distribution (tests/conftest.py, not ``addopts``, so ``-p no:xdist`` runs)."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from tests.conftest import module_fixture_group, pytest_cmdline_main, pytest_configure_node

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


def options(**given: object) -> SimpleNamespace:
    """pytest's parsed options as pytest-xdist leaves them when ``given`` is not on the command line."""
    return SimpleNamespace(**{"numprocesses": None, "dist": "no", "distload": False, **given})


@pytest.mark.parametrize(
    ("given", "dist"),
    [
        ({"numprocesses": 2}, "loadgroup"),  # the README's `-n 2`
        ({"numprocesses": "auto"}, "loadgroup"),
        ({"numprocesses": 2, "dist": "load"}, "load"),  # a --dist of the user's own is kept
        ({"numprocesses": 2, "distload": True}, "no"),  # so is --dist-load (pytest-xdist sets "load")
        ({"numprocesses": 0}, "no"),  # -n 0: one process, nothing to distribute
        ({}, "no"),  # no -n at all
    ],
)
def test_n_without_a_dist_of_its_own_distributes_by_group(given: dict[str, object], dist: str) -> None:
    config = SimpleNamespace(option=options(**given))
    pytest_cmdline_main(config)  # type: ignore[arg-type]
    assert config.option.dist == dist


def test_each_worker_is_told_to_send_its_groups_only_when_the_run_distributes_by_group() -> None:
    for dist, told in (("loadgroup", True), ("load", False)):
        node = SimpleNamespace(config=SimpleNamespace(option=options(dist=dist)), workerinput={})
        pytest_configure_node(node)
        worker = SimpleNamespace(option=options(), workerinput=node.workerinput)
        pytest_cmdline_main(worker)  # type: ignore[arg-type]
        assert getattr(worker.option, "loadgroup", False) is told
