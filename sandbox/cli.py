"""``python main.py sandbox [SCENE.json]``: the interactive sandbox's command line."""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import TYPE_CHECKING

from draw.screen import has_screen
from sim_core import InputError, add_number, parse_size
from sim_core.files import DEFAULT_SCENE as ASSETS_DEFAULT_SCENE
from sim_core.model import Scene

if TYPE_CHECKING:  # the app loads pygame_gui: only when the sandbox really starts
    from .app import AppOptions

DEFAULT_SCENE = ASSETS_DEFAULT_SCENE


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The sandbox's options, in the order ``--help`` lists them: files, recovery, window,
    target and background, then how it runs."""
    _add_file_arguments(parser)
    _add_recover_arguments(parser)
    _add_window_arguments(parser)
    _add_target_arguments(parser)
    _add_run_arguments(parser)


def _add_file_arguments(parser: argparse.ArgumentParser) -> None:
    """The scene, where screenshots go (and their scale), where Ctrl+S saves."""
    parser.add_argument(
        "scene", nargs="?", type=Path, default=DEFAULT_SCENE, help="scene file (default: the Fig. 2A scene)"
    )
    parser.add_argument(
        "--screenshots",
        type=Path,
        default=Path("screenshots"),
        metavar="DIR",
        help="folder for screenshots (P key); default screenshots/",
    )
    add_number(parser, "--scale", default=1.0, metavar="S", help="screenshot scale (default 1)")
    parser.add_argument(
        "--save",
        type=Path,
        default=None,
        metavar="PATH",
        help="where Ctrl+S saves (default: SCENE.session.json in the current folder); "
        "with --frames the session is written there at the end",
    )


def _add_recover_arguments(parser: argparse.ArgumentParser) -> None:
    """``--recover`` / ``--no-recover``: what to do with a recovery file (default: ask)."""
    recover = parser.add_mutually_exclusive_group()
    recover.add_argument(
        "--recover",
        dest="recover",
        action="store_const",
        const=True,
        default=None,
        help="restore the recovery file of unsaved pushes without asking",
    )
    recover.add_argument(
        "--no-recover",
        dest="recover",
        action="store_const",
        const=False,
        help="ignore any recovery file (it stays until the next finished push)",
    )


def _add_window_arguments(parser: argparse.ArgumentParser) -> None:
    """The window's size in px and the small state file."""
    parser.add_argument(
        "--size",
        default="1280x780",
        type=_size,
        metavar="WxH",
        help="window size in px, from 640x480 to 16384x16384 (default 1280x780)",
    )
    parser.add_argument(
        "--state-file",
        type=Path,
        default=None,
        metavar="PATH",
        help="the small state file (help shown once); default under the user's config folder",
    )


def _add_target_arguments(parser: argparse.ArgumentParser) -> None:
    """A target shape and its planner's budget; a background image and its scale in um/px."""
    parser.add_argument(
        "--target",
        metavar="CSV",
        default=None,
        help="a target shape (x_um,y_um CSV, or a name of assets/targets/) drawn under the robot, "
        "with the live shape distance; K toggles it, L plans pushes to it",
    )
    add_number(
        parser,
        "--plan-evaluations",
        default=400,
        metavar="N",
        help="model runs for the planner's optimiser when L plans to the target (default 400, "
        "as main.py plan --evaluations)",
    )
    parser.add_argument(
        "--background",
        metavar="IMAGE",
        default=None,
        help="an image (or a video's first frame) drawn beneath the chain, aligned in um "
        "(default: the scene's recorded image); B toggles it, , and . change its opacity",
    )
    add_number(
        parser, "--um-per-px", default=None, metavar="S", help="the background's scale (default: tags)"
    )


def _add_run_arguments(parser: argparse.ArgumentParser) -> None:
    """How the sandbox runs: engine, recording format, a fixed number of frames and what they leave."""
    parser.add_argument("--engine", default="auto", help="relaxation engine (default auto)")
    parser.add_argument(
        "--record-format",
        choices=("mp4", "gif"),
        default="mp4",
        help="what V records the window to, into the --screenshots folder (default mp4)",
    )
    add_number(
        parser,
        "--frames",
        default=None,
        metavar="N",
        help="run N frames and exit (a smoke test; runs without a screen, on SDL's dummy driver)",
    )
    parser.add_argument(
        "--shot",
        type=Path,
        default=None,
        metavar="PATH",
        help="with --frames: a PNG of the window's last frame",
    )


def _size(text: str) -> tuple[int, int]:
    """``--size WxH``, checked while parsing like every numeric option (:func:`sim_core.parse_size`)."""
    return parse_size(text, "--size")


def _check_screenshots(folder: Path) -> None:
    """Refuse at start-up a screenshot folder that could never be made: an existing file,
    or a path under a file (the first P press would otherwise fail)."""
    if folder.exists() and not folder.is_dir():
        raise InputError("command line", "--screenshots", f"expected a folder, but {str(folder)!r} is a file")
    parent = folder.absolute().parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise InputError(
            "command line", "--screenshots", f"expected a folder path, but {str(parent)!r} is a file"
        )


LIVE_COMPILED_FROM = 20_000
"""Point visits per time step (points x sub-steps) from which the sandbox's
``auto`` engine loads the compiled kernel: below it a plain step takes at most
about 3 ms (0.15 us per visit), well inside a frame, and the start-up saves
numba's 0.5 s. A scene opened later in the same session keeps this choice."""


def sandbox_engine(name: str, scene: Scene) -> str:
    """``auto`` -> ``plain`` for a scene small enough to drag live on the plain path."""
    if name != "auto":
        return name
    points = len(scene.initial_state().positions)
    return "plain" if points * scene.params.substeps < LIVE_COMPILED_FROM else "auto"


def options_from_args(args: argparse.Namespace, scene: Scene | None = None) -> AppOptions:
    """The :class:`sandbox.app.AppOptions` for parsed arguments (InputError if bad)."""
    from sim_core.studies import KNOWN_ENGINES

    from .app import AppOptions

    if args.engine not in KNOWN_ENGINES:
        raise InputError(
            "command line", "--engine", f"expected one of {', '.join(KNOWN_ENGINES)}, got {args.engine!r}"
        )
    _check_screenshots(args.screenshots)
    return AppOptions(
        size=args.size,
        screenshots=args.screenshots,
        screenshot_scale=args.scale,
        save_path=args.save,
        state_file=args.state_file,
        recover=args.recover,
        engine=args.engine if scene is None else sandbox_engine(args.engine, scene),
        target=args.target,
        plan_evaluations=args.plan_evaluations,
        record_format=args.record_format,
        background=args.background,
        um_per_px=args.um_per_px,
    )


def run(args: argparse.Namespace) -> int:
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    from sim_core.files import load_scene, resolve_scene_path

    args.scene = resolve_scene_path(args.scene)  # a shipped scene by name
    scene = load_scene(args.scene, args.max_input_mb)  # bad input is a one-line error before any window opens
    if args.target is not None:
        from .target import load_target

        load_target(args.target, scene)
    if args.background is not None:
        from observe.video import open_video

        # A bad image is a one-line error before any window opens.
        open_video(args.background, args.max_input_mb)
    options = options_from_args(args, scene)
    if args.frames is not None:  # a smoke run's shot shows the scene; the first start's help waits
        options.show_help = False
    if args.frames is None and not has_screen():
        # SDL would fall back to an invisible window nobody can close: refuse instead of hanging.
        raise InputError(
            "sandbox",
            "",
            "no screen found (no DISPLAY or WAYLAND_DISPLAY, or SDL_VIDEODRIVER=dummy); "
            "give --frames N to run N frames without one (--shot PNG, --save SESSION), "
            "or use main.py replay SCENE --out DIR",
        )
    if args.frames is None and args.shot is not None:
        raise InputError(
            "command line", "--shot", "expected together with --frames N (the window's last frame)"
        )
    if not has_screen():
        os.environ["SDL_VIDEODRIVER"] = "dummy"  # --frames N where no window can open
    for flag, path in (("--save", args.save), ("--shot", args.shot)):
        if path is not None and not path.parent.is_dir():
            raise InputError(
                "command line", flag, f"expected a file in an existing folder, got {str(path)!r}"
            )
    from .app import SandboxApp

    app = SandboxApp(args.scene, options)
    return app.run(args.frames, shot=args.shot, save=args.frames is not None and args.save is not None)
