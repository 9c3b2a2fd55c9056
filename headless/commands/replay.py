"""``python main.py replay SCENE.json [SCENE2.json ...] --out DIR``: headless replay.

Runs every push of each scene with SDL's dummy driver (no window, nothing
asked) and writes, per scene, into DIR (or DIR/<scene name>/ for several
scenes): result.json, final.csv, push-NN.csv, push-NN.png, final.png, and
with --figure figure.png/.svg/.pdf, with --frames frames/*.png and
animation.gif. Everything is built in a temporary folder beside DIR and
moved in at the end, so bad input leaves DIR as it was.

Exit status: 0 all pushes stationary, 1 some push hit the step limit (all
files still written), 2 bad input (nothing written).
"""

from __future__ import annotations

import argparse
import re
import sys
import unicodedata
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from headless.cli.headless_env import init_headless_display
from headless.cli.progress import Progress
from headless.cli.skeleton import begin, describe
from headless.output.staging import staged_dir
from sim_core import add_number
from sim_core.files import load_scene, resolve_scene_path
from sim_core.model import PushResult, Scene, SceneResult, run_scene
from sim_core.studies import choose_engine, estimated_visits

EPILOG = """\
files written (per scene):
  result.json        final points per robot; per push: steps, stationary, reason,
                     stress and threshold points, roles; model parameters
  final.csv          robot,index,x_um,y_um after the last push
  push-NN.csv        robot,index,x_um,y_um,displacement_um,role at the end of push NN
  push-NN.png        the state after push NN (sandbox renderer), with its path and
                     a ghost of the shape before it
  final.png          the final state
  figure.png/.svg/.pdf  (--figure) matplotlib report figure, axes in um
  frames/frame-NNNNN.png, animation.gif  (--frames) every time step

with --compare (side by side with the rod reference), per scene:
  <reading>/...      the files above, once per reading (rod included)
  compare.csv        push,label,reading,mean_um,hausdorff_um,mean_pct,hausdorff_pct:
                     distance of each geometric reading's shape to the rod's after
                     each push (symmetric mean and Hausdorff; % of the robot's length)
  compare.json       the same, with the rod's parameters
  compare.png/.svg   overlay per push: the rod's shape and each reading's

exit status: 0 converged, 1 a push stopped at the step limit or the rod's
equilibrium did not converge (files still written), 2 bad input (one-line
error; the output folder is left as it was)
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The replay command's options."""
    describe(parser, EPILOG)
    parser.add_argument("scenes", nargs="+", metavar="SCENE.json", help="scene file(s) to replay")
    parser.add_argument(
        "--out",
        required=True,
        metavar="DIR",
        help="output folder (created if missing); with several scenes one subfolder per scene name",
    )
    parser.add_argument(
        "--figure",
        action="store_true",
        help="also write a matplotlib report figure and profile.png (displacement and curvature "
        "against arc length, per push)",
    )
    add_number(
        parser,
        "--exaggerate",
        default=1.0,
        metavar="Y",
        help="stretch y Y times in the push PNGs, final.png, the frames and (with --figure or "
        "--compare) the figures, said in each (for flat scenes such as Fig. 3B/3C; default 1, true shape)",
    )
    parser.add_argument(
        "--frames", action="store_true", help="also write every time step as PNG frames and an animated GIF"
    )
    parser.add_argument(
        "--engine",
        default="auto",
        metavar="auto|plain|compiled",
        help="relaxation kernel (default auto: the compiled one where numba is installed, else plain)",
    )
    parser.add_argument(
        "--compare",
        metavar="READINGS",
        help="replay under each reading and compare with the rod reference: 'rod' (every geometric "
        "reading) or a comma list such as follow,two-sided,rod",
    )
    parser.add_argument(
        "--rod",
        metavar="ROD.json",
        help="rod parameters for --compare: a JSON object like a scene's model.rod block, or a name "
        "from assets/rods (reference: bending length 10 um); default: the scene's own model.rod block",
    )


@dataclass
class SceneOutput:
    """What was written for one scene (for the summary)."""

    name: str
    folder: Path
    files: list[str] = field(default_factory=list)
    not_converged: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def safe_name(text: str) -> str:
    """``text`` as one safe path component: unicode letters and digits, ``_``, ``.``
    and ``-`` kept (NFC), every other run of characters (separators, spaces) -> ``_``,
    no leading or trailing ``.``/``_`` (so never ``..`` or a hidden name); may be empty."""
    name = re.sub(r"[^\w.-]+", "_", unicodedata.normalize("NFC", text)).strip("._")
    # File systems allow 255 bytes per name; keep room for a "-NN" suffix and staging names.
    return name.encode("utf-8")[:MAX_NAME_BYTES].decode("utf-8", "ignore").strip("._")


MAX_NAME_BYTES = 120
"""Longest scene folder name, in UTF-8 bytes (cut at a character boundary)."""


def folder_names(scenes: list[Scene], paths: list[str]) -> list[str]:
    """One distinct, file-system-safe subfolder name per scene (its scene name)."""
    names: list[str] = []
    for scene, path in zip(scenes, paths):
        base = safe_name(scene.name) or safe_name(Path(path).stem) or "scene"
        name, n = base, 2
        while name in names:
            name, n = f"{base}-{n}", n + 1
        names.append(name)
    return names


def run(args: argparse.Namespace) -> int:
    """Replay the scenes; return the exit status."""
    begin(args, sdl=True, engine=True)
    args.scenes = [str(resolve_scene_path(p)) for p in args.scenes]  # shipped scenes by name
    scenes = [load_scene(p, args.max_input_mb) for p in args.scenes]  # all validated before anything runs
    from sim_core.studies import check_budget

    what = ", ".join(args.scenes) if len(scenes) < 4 else f"{len(scenes)} scenes"
    check_budget(scenes, what, args.max_work, frames=bool(args.frames))  # the files written count too
    compare_setup = None
    if getattr(args, "compare", None) or getattr(args, "rod", None):
        from headless.runs.compare_run import check_compare

        compare_setup = check_compare(args, scenes)
    init_headless_display()
    names = folder_names(scenes, args.scenes)
    single = len(scenes) == 1
    out = Path(args.out)
    outputs: list[SceneOutput] = []
    with staged_dir(out, owner="replay") as tmp:
        progress = Progress()
        try:
            for n, (scene, name) in enumerate(zip(scenes, names)):
                folder = tmp if single else tmp / name
                folder.mkdir(exist_ok=True)
                label = scene.name if single else f"scene {n + 1}/{len(scenes)} {scene.name}"
                output = SceneOutput(scene.name, out if single else out / name)
                if compare_setup is not None:
                    from headless.runs.compare_run import compare_scene

                    compare_scene(scene, folder, args, compare_setup, progress, label, output)
                else:
                    replay_scene(scene, folder, args, progress, label, output)
                outputs.append(output)
        finally:
            progress.close()
    return report(outputs)


def replay_scene(
    scene: Scene, folder: Path, args: argparse.Namespace, progress: Progress, label: str, output: SceneOutput
) -> None:
    """Run one scene and write its files into ``folder``; note them in ``output``."""
    from headless.reports.outputs import not_converged_messages, write_scene_outputs

    n_push = len(scene.pushes)
    done = [0]
    on_frame = None
    if progress.enabled:

        def on_frame(k: int, step: int, _pos: np.ndarray) -> None:
            progress.update(f"{label}: push {k + 1}/{n_push}, step {step}, {done[0]} push(es) done")

    def on_push(k: int, _result: PushResult) -> None:
        done[0] = k + 1
        progress.update(f"{label}: {done[0]}/{n_push} push(es) done", force=True)

    engine = choose_engine(args.engine, estimated_visits(scene), scene.params.reading)
    result = run_scene(scene, keep_frames=args.frames, on_frame=on_frame, on_push=on_push, engine=engine)
    progress.update(f"{label}: writing files", force=True)
    output.files = write_scene_outputs(
        folder, result, figure=args.figure, frames=args.frames, exaggeration=args.exaggerate
    )
    output.not_converged = not_converged_messages(result)
    output.notes = flat_note(result, args.exaggerate)


def flat_note(result: SceneResult, exaggeration: float) -> list[str]:
    """One line suggesting ``--exaggerate`` for a run flatter than 1:10 drawn at true shape."""
    from headless.reports.snapshots import suggested_exaggeration

    factor = suggested_exaggeration(result)
    if factor is None or exaggeration != 1.0:
        return []
    return [f"the shapes are flatter than 1:10: --exaggerate {factor:g} stretches y in the PNGs and figures"]


def shown_folder(folder: Path) -> str:
    """``folder`` as given, with its absolute path in brackets only when that says more."""
    absolute = folder.absolute()
    return str(folder) if str(absolute) == str(folder) else f"{folder} ({absolute})"


def report(outputs: list[SceneOutput]) -> int:
    """Print where the files are and whether every push converged; return the exit status."""
    status = 0
    for output in outputs:
        state = "not converged" if output.not_converged else "converged"
        print(f"{output.name}: {state}; files in {shown_folder(output.folder)}:")
        print(f"  {', '.join(output.files)}")
        for note in output.notes:
            print(f"  note: {note}")
        for problem in output.not_converged:
            print(f"warning: {output.name}: {problem}; results written, not converged", file=sys.stderr)
            status = 1
    return status
