"""The README's report figures: a replay figure and a sweep summary, made by the commands' code.

Written by ``python -m headless.reports.shape_figures DIR`` (with the letters PKU):
``DIR/figure.png`` (``replay --figure`` of the Fig. 3C scene: a flat robot
framed to its data) and ``DIR/sweep-summary.png`` (``sweep`` of Fig. 2A over
200 thresholds from 1 % to 30 %).
"""

from __future__ import annotations

from pathlib import Path

from headless.reports.figure import save_figure, shape_figure
from headless.reports.sweep_summary import write_summary
from sim_core.files import SCENES_DIR, load_scene
from sim_core.model import run_scene
from sim_core.studies import param_variants, run_variants


def readme_figures(out_dir: str | Path) -> list[str]:
    """Write figure.png and sweep-summary.png into ``out_dir``; return their names."""
    out = Path(out_dir)
    fig3c = run_scene(load_scene(SCENES_DIR / "fig3c.json"))
    names = save_figure(shape_figure(fig3c), out / "figure", formats=("png",))
    scene = load_scene(SCENES_DIR / "fig2a.json")
    grid = [{"threshold": 0.01 + (0.3 - 0.01) * k / 199} for k in range(200)]
    variants = param_variants(scene, grid)
    results = run_variants(variants, workers=1)
    finals = [r.final for r in results]
    names.append(write_summary(out / "sweep-summary.png", variants, finals, grid, ["threshold"]))
    return names
