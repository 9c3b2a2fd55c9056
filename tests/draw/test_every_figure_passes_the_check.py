"""Every still figure the project writes passes the figure check (tests/draw/figure_check.py),
on an ordinary scene (Fig. 2A), flat ones (Fig. 3B, 3C) and a tall one; and the check itself
fails on each fault planted in an otherwise clean figure.

The figures are the ones the commands build: each command runs in this process with
``save_figure`` (the one door every matplotlib figure leaves by) and ``draw.plot_paint.save_plot``
(the door of the figures drawn with the project's own renderer, checked by
tests/draw/plot_check.py under the same rules) replaced by recorders, so the Figure and Plot
objects checked are exactly the ones that would be written.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from draw.palette import BLUE, VERMILLION, hex_colour
from draw.plot import Plot
from tests import builders
from tests.conftest import SCENES
from tests.draw.figure_check import figure_problems
from tests.draw.plot_check import plot_problems

FLAT = ("fig3b", "fig3c")
ORDINARY = "fig2a"


def tall_scene_dict() -> dict[str, object]:
    """A 120 µm upright robot whose top is pushed 30 µm to the right (taller than wide)."""
    push = {"label": "top 30 um right", "stress": [{"robot": "robot", "near_um": [10, 130],
                                                     "path_um": [[40, 130]]}]}  # fmt: skip
    return builders.scene_dict([builders.robot([[10, 10], [10, 130]], "robot")], [push], name="tall",
                               model={"reading": "net"})  # fmt: skip


@pytest.fixture
def recorded(monkeypatch: pytest.MonkeyPatch) -> Iterator[list[tuple[str, Figure | Plot]]]:
    """(file stem, Figure or Plot) of every figure a command saves in this test, written as usual."""
    import draw.plot_paint as plot_paint
    import headless.reports.figure as figure_module

    real, real_plot = figure_module.save_figure, plot_paint.save_plot
    seen: list[tuple[str, Figure | Plot]] = []

    def record(fig: Figure, base: object, formats: tuple[str, ...] = ("png",)) -> list[str]:
        seen.append((Path(str(base)).name, fig))
        return real(fig, base, formats=("png",))  # one format is enough to be checked

    def record_plot(plot: Plot, path: str) -> None:
        seen.append((Path(str(path)).stem, plot))
        real_plot(plot, path)

    monkeypatch.setattr(figure_module, "save_figure", record)
    monkeypatch.setattr(plot_paint, "save_plot", record_plot)
    yield seen


def run_command(argv: list[str]) -> None:
    import main

    assert main.main(argv) in (0, 1)  # 1: a push at its step limit still writes its figures


def assert_passes(figures: list[tuple[str, Figure | Plot]], expected: set[str]) -> None:
    assert {name for name, _ in figures} >= expected
    faults = {name: plot_problems(f) if isinstance(f, Plot) else figure_problems(f) for name, f in figures}
    assert faults == {name: [] for name, _ in figures}


# ---- the check fails on planted faults -----------------------------------------------------------


def clean_figure() -> Figure:
    """A figure that passes: two data lines filling the panel, legend outside, labelled axes."""
    fig = Figure(figsize=(5.0, 3.2), dpi=100, layout="constrained")
    ax = fig.add_subplot()
    x = np.linspace(0.0, 100.0, 50)
    ax.plot(x, np.sin(x / 16.0) * 10.0, color=hex_colour(BLUE), label="after push 1")
    ax.plot(x, np.cos(x / 16.0) * 10.0, color=hex_colour(VERMILLION), label="after push 2")
    ax.set_xlabel("x (\u00b5m)")
    ax.set_ylabel("y (\u00b5m)")
    ax.set_title("clean")
    fig.legend(loc="outside lower center", ncols=2, frameon=False)
    return fig


def test_a_clean_figure_passes() -> None:
    assert figure_problems(clean_figure()) == []


PLANTS: dict[str, tuple[Callable[[Figure], None], str]] = {
    "two texts on one spot": (
        lambda f: [f.axes[0].text(50, 12, "peak here", ha="center") for _ in (1, 2)] and None,
        "overlaps text",
    ),
    "a title over the x label": (lambda f: f.text(0.5, 0.2, "x (\u00b5m) repeated", ha="center"), "overlaps"),
    "an off-palette colour": (
        lambda f: f.axes[0].plot([0, 100], [0, 1], color="#1f77b4") and None,
        "colour #1f77b4 is not in draw/palette.py",
    ),
    "matplotlib's default colour": (
        lambda f: f.axes[0].plot([0, 100], [1, 0]) and None,
        "not in draw/palette",
    ),
    "a legend over the data": (lambda f: f.axes[0].legend(loc="center") and None, "covers"),
    "'um' on an axis": (lambda f: f.axes[0].set_xlabel("x (um)"), "uses 'um'"),
    "mathtext mu": (lambda f: f.axes[0].set_ylabel(r"y ($\mu$m)"), "'\\mu'"),
    "alpha in words": (lambda f: f.axes[0].set_title("alpha = 0.5"), "'alpha'"),
    "a threshold as a fraction": (lambda f: f.axes[0].set_title("threshold = 0.05"), "not in %"),
    "an axis without a unit": (lambda f: f.axes[0].set_ylabel("displacement"), "names no unit"),
    "an axis without a label": (lambda f: f.axes[0].set_xlabel(""), "has no label"),
    "a title wider than the figure": (lambda f: f.suptitle("a very long title " * 8), "cut off"),
    "data in a corner": (lambda f: f.axes[0].set_xlim(-500, 150), "data fill"),
    "empty space above": (
        lambda f: f.get_layout_engine().set(rect=(0, 0, 1, 0.7)),
        "height at the top",
    ),
}


@pytest.mark.parametrize("plant", sorted(PLANTS))
def test_the_check_finds_a_planted_fault(plant: str) -> None:
    fig = clean_figure()
    make, expected = PLANTS[plant]
    make(fig)
    problems = figure_problems(fig)
    assert any(expected in p for p in problems), problems


def test_a_figure_that_says_it_is_exaggerated_may_leave_the_panel_part_empty() -> None:
    fig = clean_figure()
    fig.axes[0].set_ylim(-100, 100)
    assert any("data fill" in p for p in figure_problems(fig))
    fig.axes[0].set_ylabel("y (\u00b5m), vertical exaggeration \u00d73")
    assert figure_problems(fig) == []


# ---- every figure the project writes -------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("name", [ORDINARY, *FLAT, "tall"])
def test_replay_figures(name: str, tmp_path: Path, recorded: list[tuple[str, Figure | Plot]]) -> None:
    scene = SCENES / f"{name}.json" if name != "tall" else builders.write_scene(tmp_path / "tall.json",
                                                                               tall_scene_dict())  # fmt: skip
    run_command(["replay", str(scene), "--out", str(tmp_path / "out"), "--figure", "--engine", "plain"])
    assert_passes(recorded, {"figure", "profile"})


@pytest.mark.slow
def test_a_flat_scene_exaggerated(tmp_path: Path, recorded: list[tuple[str, Figure | Plot]]) -> None:
    argv = ["replay", str(SCENES / "fig3b.json"), "--out", str(tmp_path / "out"), "--figure"]
    run_command([*argv, "--exaggerate", "4", "--engine", "plain"])
    assert_passes(recorded, {"figure", "profile"})


@pytest.mark.slow
@pytest.mark.parametrize("name", [ORDINARY, "fig3b"])
def test_rod_compare_figure(name: str, tmp_path: Path, recorded: list[tuple[str, Figure | Plot]]) -> None:
    argv = ["replay", str(SCENES / f"{name}.json"), "--out", str(tmp_path / "out"), "--compare", "rod"]
    run_command([*argv, "--rod", "reference", "--engine", "plain"])
    assert_passes([(n, f) for n, f in recorded if n == "compare"], {"compare"})


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "params"),
    [
        (ORDINARY, ["threshold=0.01:0.3:5", "reading=follow,net"]),  # a legend, two panels
        (ORDINARY, ["threshold=0.01:0.3:20"]),  # a colour bar
        ("fig3c", ["alpha=0.2:0.5:4"]),  # flat (net: alpha <= 0.5)
        ("tall", ["threshold=0.02:0.2:3", "alpha=0.3:0.5:2"]),
    ],
)
def test_sweep_figures(
    name: str, params: list[str], tmp_path: Path, recorded: list[tuple[str, Figure | Plot]]
) -> None:
    scene = SCENES / f"{name}.json" if name != "tall" else builders.write_scene(tmp_path / "tall.json",
                                                                               tall_scene_dict())  # fmt: skip
    argv = ["sweep", str(scene), "--out", str(tmp_path / "out"), "--workers", "1", "--engine", "plain"]
    for p in params:
        argv += ["--param", p]
    run_command(argv)
    assert_passes(recorded, {"overlay", "summary"})


@pytest.mark.slow
@pytest.mark.parametrize(
    ("letter", "driven"),
    [("K", ["right:0", "right:14", "right:16", "right:30"]), ("U", []), ("P", ["robot:-1"])],
)
def test_plan_figure(
    letter: str, driven: list[str], tmp_path: Path, recorded: list[tuple[str, Figure | Plot]]
) -> None:
    argv = ["plan", "--scene", str(SCENES / f"fig4b-{letter}.json"), "--target", letter]
    argv += ["--out", str(tmp_path / "out"), "--evaluations", "0", "--engine", "plain"]
    for d in driven:
        argv += ["--driven", d]
    run_command(argv)
    assert_passes(recorded, {"plan"})


def observed_csv(tmp_path: Path, name: str, reading: str) -> Path:
    """The final shape of scene ``name`` under ``reading``, as a fit's observed CSV."""
    from headless.reports.export import write_final_csv
    from sim_core.files.scene import load_scene
    from sim_core.model.runner import run_scene

    scene = load_scene(SCENES / f"{name}.json")
    scene = scene.with_params(scene.params.with_changes(reading=reading))
    path = tmp_path / f"{name}-{reading}.csv"
    write_final_csv(path, run_scene(scene, engine="plain"))
    return path


@pytest.mark.slow
@pytest.mark.parametrize("name", [ORDINARY, "fig3b"])
def test_fit_figure(name: str, tmp_path: Path, recorded: list[tuple[str, Figure | Plot]]) -> None:
    observed = observed_csv(tmp_path, name, "two-sided")
    argv = ["fit", "--scene", str(SCENES / f"{name}.json"), "--observed", str(observed), "--reading", "net"]
    run_command([*argv, "--out", str(tmp_path / "out"), "--evaluations", "8", "--workers", "1"])
    assert_passes(recorded, {"fit"})


def distance_rows(frames: int, spike_at: int | None) -> list[dict[str, float]]:
    t = np.arange(frames) / 10.0
    mean = 0.2 + 0.05 * t
    if spike_at is not None:
        mean[spike_at] = 12.0
    return [{"time_s": float(a), "mean_um": float(m), "max_um": float(3 * m), "robot_length_um": 140.0}
            for a, m in zip(t, mean)]  # fmt: skip


@pytest.mark.parametrize(("frames", "spike_at"), [(132, None), (132, 0), (2, None), (400, 399)])
def test_distance_figure(frames: int, spike_at: int | None) -> None:
    from headless.reports.distance_figure import distance_figure

    assert figure_problems(distance_figure(distance_rows(frames, spike_at))) == []
