"""All the files of one scene run, written into one folder.

The replay writes these for every scene; other batch commands can call
:func:`write_scene_outputs` on their own :class:`~sim_core.model.runner.SceneResult`
to give the same set of files. Imports pygame (the renderer), so call
:func:`headless.cli.headless_env.init_headless_display` first.
"""

from __future__ import annotations

from pathlib import Path

from headless.reports.export import push_file_stem, write_final_csv, write_push_csv, write_result_json
from headless.reports.snapshots import framed_view, stretch_for, write_snapshots
from sim_core.model import SceneResult


def write_scene_outputs(
    folder: str | Path,
    result: SceneResult,
    *,
    figure: bool = False,
    frames: bool = False,
    exaggeration: float = 1.0,
) -> list[str]:
    """Write result.json, final.csv, push-NN.csv/.png, final.png and, if asked, the
    matplotlib figures (figure.png/.svg/.pdf; profile.*: displacement and curvature along the
    robot) and the step frames (frames/, animation.gif; the run must have kept its frames).
    Return the names written, in order. ``exaggeration`` stretches y in figure.png, the push
    PNGs, final.png and the frames, each saying so.

    ``folder`` should be a staging folder (:mod:`headless.output.staging`).
    """
    folder = Path(folder)
    files = ["result.json", "final.csv"]
    write_result_json(folder / "result.json", result)
    write_final_csv(folder / "final.csv", result)
    for k in range(len(result.pushes)):
        name = f"{push_file_stem(k)}.csv"
        write_push_csv(folder / name, result, k)
        files.append(name)
    stretch = stretch_for(result, exaggeration)
    view = framed_view(result, stretch=stretch)
    files += write_snapshots(folder, result, view, stretch)
    if figure:
        from headless.reports.figure import save_figure, shape_figure
        from headless.reports.push_profile import profile_figure

        files += save_figure(shape_figure(result, exaggeration=exaggeration), folder / "figure")
        files += save_figure(profile_figure(result), folder / "profile")
    if frames:
        from headless.reports.frames import write_frames

        written = write_frames(folder, result, view, stretch)
        files += [f"frames/ ({len(written) - 1} PNG)", written[-1]]
    return files


def not_converged_messages(result: SceneResult) -> list[str]:
    """One line per push that stopped at the step limit, or whose rod equilibrium did not
    converge (empty when all converged)."""
    out = []
    max_steps = result.scene.params.max_steps
    for k, (spec, push) in enumerate(zip(result.scene.pushes, result.pushes)):
        if not push.stationary:
            what = f" ({spec.label})" if spec.label else ""
            if push.reason == "not_converged":
                rod = result.scene.rod
                limit = rod.max_iterations if rod is not None else "?"
                step = getattr(push, "failed_step", push.steps)
                residual = getattr(push, "residual_force", float("nan"))
                out.append(
                    f"push {k + 1}{what}: the rod's equilibrium did not converge at step {step} "
                    f"within model.rod.max_iterations = {limit} Newton iterations "
                    f"(force residual {residual:.3g} nN)"
                )
                continue
            out.append(
                f"push {k + 1}{what} stopped at the step limit after {push.steps} steps "
                f"(model.max_steps = {max_steps}) without becoming stationary"
            )
    return out
