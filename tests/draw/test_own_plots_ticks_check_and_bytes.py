"""The project's own plots (draw/plot.py, draw/plot_paint.py): ticks a reader can read, the figure
check (tests/draw/plot_check.py) passing a clean plot and failing on each planted fault, the
sweep's summary passing it in every shape a sweep gives it, and the same bytes every time."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pygame
import pytest

from draw import plot_paint
from draw.palette import BLUE, VERMILLION
from draw.plot import Box, Plot, limits, nice_ticks, tick_text
from tests.draw.plot_check import plot_problems

# ---- ticks and limits, worked by hand ------------------------------------------------------------


@pytest.mark.parametrize(
    ("lo", "hi", "integer", "ticks"),
    [
        (-0.45, 30.45, False, [0, 5, 10, 15, 20, 25, 30]),  # 30.9 / 9 = 3.4 -> steps of 5
        (0.0, 9.0, False, [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]),  # exactly 1 a step: both ends kept
        (0.0075, 0.0205, False, [0.008, 0.010, 0.012, 0.014, 0.016, 0.018, 0.020]),
        (11.4, 12.6, True, [12]),  # a count that never changes: one whole tick, not 11.5
        (10.2, 27.8, True, [12, 14, 16, 18, 20, 22, 24, 26]),
        (-3.0, -1.0, False, [-3.0, -2.75, -2.5, -2.25, -2.0, -1.75, -1.5, -1.25, -1.0][::2]),
    ],
)
def test_nice_ticks(lo: float, hi: float, integer: bool, ticks: list[float]) -> None:
    assert nice_ticks(lo, hi, integer=integer) == pytest.approx(ticks)


def test_tick_labels_carry_the_digits_of_their_step() -> None:
    ticks = [0.008, 0.010, 0.012]
    assert [tick_text(v, ticks) for v in ticks] == ["0.008", "0.010", "0.012"]
    assert [tick_text(v, [0.0, 2.5, 5.0]) for v in (0.0, 2.5)] == ["0.0", "2.5"]
    assert tick_text(-0.0, [-5.0, 0.0, 5.0]) == "0"
    assert tick_text(150.0, [100.0, 150.0]) == "150"


def test_limits_at_their_edges() -> None:
    assert limits([0.0, 10.0]) == pytest.approx((-0.5, 10.5))
    assert limits([12.0, 12.0]) == pytest.approx((11.4, 12.6))  # one value: +-5 % of it
    assert limits([0.0]) == (-0.5, 0.5)
    assert limits([np.nan, np.nan]) == (0.0, 1.0)  # nothing to show (no stress point)
    assert limits([np.nan, 1.0, 3.0]) == pytest.approx((0.9, 3.1))


# ---- the check on planted faults -----------------------------------------------------------------


def clean_plot(ylabel: str = "y (\u00b5m)") -> Plot:
    """Two lines filling one panel, labelled axes (the y axis ``ylabel``), a legend below, a title."""
    plot = Plot((5.0, 3.4), dpi=100)
    x = np.linspace(0.0, 100.0, 50)
    panel = plot.panel(Box(75, 40, 480, 245), limits(x), (-11.0, 11.0))
    a = plot.line(panel, x, np.sin(x / 16.0) * 10.0, BLUE, 1.4, label="after push 1")
    b = plot.line(panel, x, np.cos(x / 16.0) * 10.0, VERMILLION, 1.4, 2.5, label="after push 2")
    panel.xlabel, panel.ylabel = "x (\u00b5m)", ylabel
    plot.axes_texts(panel)
    plot.legend([a, b], plot.width / 2, plot.height - 4, 2, 8.0)
    plot.text(plot.width / 2, 6, "clean", 11.0, va="top")
    return plot


def test_a_clean_plot_passes() -> None:
    assert plot_problems(clean_plot()) == []


PLANTS: dict[str, tuple[Callable[[Plot], object], str]] = {
    "two texts on one spot": (lambda p: [p.text(200, 100, "peak here", 10) for _ in (1, 2)], "overlaps"),
    "an off-palette colour": (lambda p: p.line(p.panels[0], [0, 100], [0, 1], (31, 119, 180), 1), "#1f77b4"),
    "a legend over the data": (lambda p: p.legend(p.panels[0].series, 280, 200, 1, 10), "covers"),
    "a text over the data": (lambda p: p.text(280, 143, "over the lines", 10), "covers"),
    "a threshold as a fraction": (lambda p: p.text(250, 20, "threshold = 0.05", 8), "not in %"),
    "a title wider than the figure": (lambda p: p.text(250, 20, "a very long title " * 6, 11), "cut off"),
    "data in a corner": (lambda p: setattr(p.panels[0], "series", [_shrunk(p)]), "data fill"),
    "empty space below": (lambda p: setattr(p, "height", p.height * 2), "height at the bottom"),
}


def _shrunk(plot: Plot):  # type: ignore[no-untyped-def]
    """The first line squeezed into the panel's left fifth."""
    series = plot.panels[0].series[0]
    series.xy = series.xy.copy()
    series.xy[:, 0] = 75 + (series.xy[:, 0] - 75) / 5
    return series


@pytest.mark.parametrize(
    ("ylabel", "expected"),
    [("y (um)", "uses 'um'"), ("displacement", "names no unit"), ("", "has no label"),
     ("y ($\\mu$m)", "'\\mu'")],
)  # fmt: skip
def test_the_check_finds_a_wrong_axis_label(ylabel: str, expected: str) -> None:
    problems = plot_problems(clean_plot(ylabel))
    assert any(expected in p for p in problems), problems


@pytest.mark.parametrize("plant", sorted(PLANTS))
def test_the_check_finds_a_planted_fault(plant: str) -> None:
    plot = clean_plot()
    make, expected = PLANTS[plant]
    make(plot)
    problems = plot_problems(plot)
    assert any(expected in p for p in problems), problems


# ---- the sweep's summary in every shape a sweep gives it -----------------------------------------


def _summary(grid: list[dict[str, float | str]], names: list[str], pushes: bool = True) -> Plot:
    from headless.reports.sweep_summary import summary_figure
    from sim_core.files.scene import load_scene
    from sim_core.studies.batch import param_variants, run_variant
    from tests.conftest import SCENES

    scene = load_scene(SCENES / "fig2a.json")
    scene = scene if pushes else scene.with_pushes([])
    variants = param_variants(scene, grid)
    finals = [run_variant(v, engine="plain").final for v in variants]
    return summary_figure(variants, finals, grid, names, "fig2a: test")


THRESHOLDS = [0.02, 0.1, 0.2, 0.3]


@pytest.mark.slow  # runs its variants
@pytest.mark.parametrize(
    ("grid", "names"),
    [
        ([{"threshold": t} for t in THRESHOLDS], ["threshold"]),
        ([{"threshold": t, "reading": r} for r in ("follow", "net") for t in THRESHOLDS],
         ["threshold", "reading"]),
        ([{"reading": r} for r in ("follow", "two-sided", "net")], ["reading"]),  # names on the x axis
        # seven combinations of the others: one scatter under an "all values of" title
        ([{"threshold": t, "alpha": 0.2 + 0.05 * k} for k in range(7) for t in (0.05, 0.2)],
         ["threshold", "alpha"]),
    ],
)  # fmt: skip
def test_the_summary_passes_the_check(grid: list[dict[str, float | str]], names: list[str]) -> None:
    plot = _summary(grid, names)
    assert plot_problems(plot) == []
    texts = [t.text for t in plot.texts]
    assert "threshold (%)" in texts or "reading" in texts  # the x axis in words with its unit
    if names == ["reading"]:
        assert {"follow", "two-sided", "net"} <= set(texts)
    if len(names) == 2 and len(grid) > 8:
        assert not plot.legends and any(t.startswith("all values of \u03b1") for t in texts)
    if names == ["threshold", "reading"]:
        (legend,) = plot.legends
        assert [t.text for _, t in legend.entries] == ["reading = follow", "reading = net"]


@pytest.mark.slow  # runs its variants
def test_a_sweep_without_pushes_has_no_far_end_and_still_draws() -> None:
    plot = _summary([{"threshold": 0.1}, {"threshold": 0.2}], ["threshold"], pushes=False)
    assert np.isnan(plot.panels[0].series[0].xy[:, 1]).all()  # no stress point: no far end
    assert plot_problems(plot) == []
    assert len(plot_paint.png_bytes(plot)) > 1000


# ---- the PNG -------------------------------------------------------------------------------------


def test_same_plot_same_bytes_even_after_pygame_quit() -> None:
    first = plot_paint.png_bytes(clean_plot())
    pygame.quit()  # the fonts made before are dead; the next plot makes them again
    assert plot_paint.png_bytes(clean_plot()) == first


def test_the_png_shows_the_lines_in_their_colours(tmp_path: Path) -> None:
    path = tmp_path / "plot.png"
    plot_paint.save_plot(clean_plot(), path)
    pixels = pygame.surfarray.array3d(pygame.image.load(str(path)))
    assert pixels.shape[:2] == (500, 340)
    for colour in (BLUE, VERMILLION):  # each line's own colour, exactly, somewhere along it
        assert (pixels == colour).all(axis=2).sum() > 50


def test_a_failing_write_leaves_no_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def full(plot: Plot) -> bytes:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(plot_paint, "png_bytes", full)
    with pytest.raises(OSError):
        plot_paint.save_plot(clean_plot(), tmp_path / "plot.png")
    assert list(tmp_path.iterdir()) == []


# ---- the sequential map without matplotlib -------------------------------------------------------


def test_the_sequential_map_is_viridis_short_of_its_yellow_in_both_renderers() -> None:
    from matplotlib import colormaps
    from matplotlib.colors import ListedColormap

    from draw.palette import SEQUENTIAL_RANGE, sequential_rgb, sequential_table

    table = np.array(sequential_table(), dtype=float)
    viridis = colormaps["viridis"](np.linspace(*SEQUENTIAL_RANGE, 256))[:, :3] * 255
    assert np.abs(table - viridis).max() <= 3.6  # a colour, not a lookalike
    lightness = table @ [0.2126, 0.7152, 0.0722]
    # ordered values stay ordered in grey too (rounding to whole RGB dips a quarter of a level)
    assert (np.diff(lightness[::8]) > 0).all() and np.diff(lightness).min() > -0.25
    # a matplotlib map of the same table picks the same entry for the same value, edges too
    t = np.array([0.0, 1 / 256 - 1e-12, 1 / 256, 0.5, 1 - 1e-12, 1.0])
    same_table = ListedColormap([tuple(c / 255 for c in rgb) for rgb in sequential_table()])
    mpl = np.round(same_table(t)[:, :3] * 255)
    assert mpl.tolist() == [list(sequential_rgb(float(v))) for v in t]
    assert sequential_rgb(-0.5) == sequential_rgb(0.0) and sequential_rgb(7.0) == sequential_rgb(1.0)


@pytest.mark.slow  # a whole sweep in a fresh interpreter
def test_a_sweep_draws_its_figures_without_loading_matplotlib(tmp_path: Path) -> None:
    from tests.layers.test_commands_load_only_what_they_use import FIG2A, heavy_modules_after

    rc, loaded = heavy_modules_after("sweep", FIG2A, "--param", "threshold=0.05:0.3:3", "--out",
                                     str(tmp_path / "s"), "--workers", "1", "--engine", "plain",
                                     watch=("matplotlib",))  # fmt: skip
    assert rc == 0 and loaded == []
    assert {p.name for p in (tmp_path / "s").iterdir()} >= {"overlay.png", "summary.png"}


@pytest.mark.parametrize(("width", "height"), [(1, 1), (3, 2), (37, 5)])
def test_the_png_writer_round_trips_every_pixel(width: int, height: int, tmp_path: Path) -> None:
    rgb = np.random.default_rng(7).integers(0, 256, (height, width, 3), dtype=np.uint8)
    path = tmp_path / "p.png"
    path.write_bytes(plot_paint.png_encode(rgb.tobytes(), width, height))
    back = pygame.surfarray.array3d(pygame.image.load(str(path))).transpose(1, 0, 2)
    assert np.array_equal(back, rgb)
