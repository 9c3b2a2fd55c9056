"""Every picture of the README and docs/, made by the commands' own code from the shipped scenes.

    python -m headless.reports.readme_figures [DIR]        (DIR defaults to docs/img)

writes, all from the scenes as shipped, which name the model's default reading (``net``):

- ``figure.png``: ``replay --figure`` of the Fig. 3C scene (a flat robot framed to its data);
- ``sweep-summary.png``: ``sweep`` of Fig. 2A over 200 thresholds from 1 % to 30 %;
- ``pku.png`` / ``pku.svg``: the letters P, K and U planned for the Fig. 4B scenes;
- ``compare-fig2a.png`` / ``compare-fig2a-distance.png``: the microscope worked example of
  docs/microscope.md run as written (its prediction is the traced scene's reading, the default);
- ``sandbox.png``: the sandbox driven by posted mouse events (``python -m sandbox.readme_image``,
  run as a child process: headless/ never imports the sandbox).

About a minute and a half in all on a quiet 2-core machine.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from sim_core.files import ROOT, SCENES_DIR, load_scene
from sim_core.model import run_scene
from sim_core.studies import param_variants, run_variants

from .figure import save_figure, shape_figure
from .sweep_summary import write_summary

WORKED_EXAMPLE = (
    ("synth", "assets/scenes/fig2a.json", "--out", "observed.mp4", "--set", "reading=two-sided"),
    ("trace", "observed.mp4", "--um-per-px", "0.5", "--out", "traced.json"),
    ("track", "observed.mp4", "--scene", "traced.json", "--point", "150,10", "--out", "track.csv"),
    ("import-track", "track.csv", "--scene", "traced.json", "--out", "predicted.json"),
    ("compare", "observed.mp4", "--scene", "predicted.json", "--out", "comparison", "--at", "1,2,6"),
)
"""docs/microscope.md's worked example, command by command (paths relative to a scratch folder)."""


def readme_figures(out_dir: str | Path) -> list[str]:
    """Write figure.png and sweep-summary.png into ``out_dir`` from the shipped scenes; return their names."""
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


def _run(args: list[str], cwd: Path) -> None:
    """Run one child command; its failure stops the picture command with the child's own message."""
    env = {**os.environ, "SDL_VIDEODRIVER": "dummy", "SDL_AUDIODRIVER": "dummy"}
    env["PYGAME_HIDE_SUPPORT_PROMPT"] = "1"
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH", "")]))
    subprocess.run([sys.executable, *args], cwd=cwd, env=env, check=True, stdout=subprocess.DEVNULL)


def compare_figures(out_dir: str | Path) -> list[str]:
    """Run the microscope worked example in a scratch folder; keep its 6 s frame and distance plot."""
    out = Path(out_dir)
    with tempfile.TemporaryDirectory() as d:
        scratch = Path(d)
        for command in WORKED_EXAMPLE:
            args = [str(ROOT / a) if a.startswith("assets/") else a for a in command]
            _run([str(ROOT / "main.py"), *args], scratch)
        shutil.copyfile(scratch / "comparison" / "at-6s.png", out / "compare-fig2a.png")
        shutil.copyfile(scratch / "comparison" / "distance.png", out / "compare-fig2a-distance.png")
    return ["compare-fig2a.png", "compare-fig2a-distance.png"]


def sandbox_picture(out_dir: str | Path) -> list[str]:
    """The sandbox picture, made by the sandbox's own script in a child process."""
    _run(["-m", "sandbox.readme_image", str(Path(out_dir).resolve() / "sandbox.png")], ROOT)
    return ["sandbox.png"]


def main(argv: list[str]) -> int:
    """Make DIR (default docs/img) and write every picture; exit 2 with one line on a failure."""
    from .shape_figures import pku_figure

    if len(argv) > 1 or (argv and argv[0].startswith("-")):
        # An option is never a folder: `--help` once made a folder of that name full of figures.
        usage = "usage: python -m headless.reports.readme_figures [DIR]   (DIR defaults to docs/img)"
        asked = argv == ["-h"] or argv == ["--help"]
        print(
            usage if asked else f"error: command line: {' '.join(argv)!r}: expected one folder; {usage}",
            file=sys.stdout if asked else sys.stderr,
        )
        return 0 if asked else 2
    out = Path(argv[0] if argv else ROOT / "docs" / "img")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        print(f"error: {out}: cannot make the folder: {err.strerror or err}", file=sys.stderr)
        return 2
    try:
        names = [*readme_figures(out), *pku_figure(str(out))]
        names += [*compare_figures(out), *sandbox_picture(out)]
    except OSError as err:
        print(f"error: {out}: cannot write the figures: {err.strerror or err}", file=sys.stderr)
        return 2
    except subprocess.CalledProcessError as err:
        command = " ".join(map(str, err.cmd[1:]))
        print(f"error: {out}: {command} failed with exit {err.returncode}", file=sys.stderr)
        return 2
    print(", ".join(names))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
