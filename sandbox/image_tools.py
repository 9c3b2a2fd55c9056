"""The sandbox's micrograph tools: the background image, scale calibration, tracing by hand.

Keys (rows of :data:`sandbox.controls.TABLE` whose handler,
``Actions.image_tool``, calls :meth:`ImageTools.do`; while a tool is in use it
takes every key and left click first):

- ``B``: show or hide the background image; ``,`` / ``.``: its opacity down / up.
- ``C``: calibrate: click both ends of the image's scale bar, type its length
  in um, Enter. The um per px is set, and saved in the scene's ``image``
  record (the sandbox's save file, at once).
- ``A``: add a robot by hand: click along the filament, Enter adds the robot
  (Backspace drops the last click, Esc cancels).

The image comes from ``--background IMAGE`` or the scene's recorded image;
it is drawn beneath the chain (:func:`draw.render.draw_frame`'s underlay). A
video plays in step with the model's time (the steps of the finished pushes
and of the one running: a drag, or a plan's visible playback).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pygame

from draw.render import font
from draw.view import View
from observe.pixels import PixelMap
from observe.scale import image_record, recorded_image_path
from sim_core import InputError
from sim_core.files import scene_from_dict
from sim_core.model import RobotSpec, Scene

from .background import OPACITY_STEP, Background

ACTIONS = ("toggle_background", "background_fainter", "background_stronger", "calibrate", "trace_by_hand")
"""This module's actions, numbered as the ``args`` of their rows in :data:`sandbox.controls.TABLE`."""
MARK = (255, 200, 0)


class ImageTools:
    """Background, calibration and hand tracing for one sandbox (:class:`sandbox.state.AppState`).

    ``app`` is used for its ``view``, ``session``, ``message``, ``save_path``,
    ``options.engine`` and ``playback`` (duck-typed: the state imports this
    module); ``save`` and ``write_recovery`` are :class:`sandbox.storage.Storage`'s.
    """

    def __init__(
        self,
        app: Any,
        background: Background | None,
        save: Callable[[], Path | None],
        write_recovery: Callable[[Any], None],
    ) -> None:
        self.app = app
        self.background = background
        self.save = save
        self.write_recovery = write_recovery
        self.mode: str | None = None
        self.clicks_px: list[tuple[float, float]] = []  # screen positions of this tool's clicks
        self.text = ""

    @classmethod
    def for_scene(
        cls,
        app: Any,
        scene: Scene,
        path: str | None,
        um_per_px: float | None,
        save: Callable[[], Path | None],
        write_recovery: Callable[[Any], None],
    ) -> ImageTools:
        """Tools with the background from ``path`` (``--background``) or the scene's recorded image.

        A bad ``path`` raises :class:`InputError`; a recorded image that is missing is
        only reported on the status line (the scene still opens).
        """
        background = None
        if path is not None:
            background = Background.load(path, scene, um_per_px)
        else:
            recorded = recorded_image_path(scene)
            if recorded is not None:
                try:
                    background = Background.load(recorded, scene, um_per_px)
                except InputError as err:
                    app.message = f"background not shown: {err}"
        return cls(app, background, save, write_recovery)

    # -------------------------------------------------------------- drawing
    def underlay(self, surface: pygame.Surface, view: View) -> None:
        """Draw the background image (beneath the chain); a video at the model's time."""
        if self.background is not None:
            self.background.show_time(self.model_time_s())
            self.background.draw(surface, view)

    def model_time_s(self) -> float:
        """Time steps taken since the scene's start (finished pushes and the one running) times dt_s."""
        session = self.app.session
        steps = sum(e.steps for e in session.history)
        if session.drag is not None:
            steps += session.drag.run.steps
        playback = getattr(self.app, "playback", None)
        if playback is not None and getattr(playback, "run", None) is not None:
            steps += playback.run.steps
        return steps * session.params.dt_s

    def draw_overlay(self, surface: pygame.Surface) -> None:
        """The clicks of the tool in use and its prompt."""
        if self.mode is None:
            return
        if len(self.clicks_px) >= 2:
            pygame.draw.lines(surface, MARK, False, self.clicks_px, 2)
        for p in self.clicks_px:
            pygame.draw.circle(surface, MARK, p, 5, 2)
        surface.blit(font(22).render(self.prompt(), True, (200, 0, 0)), (10, 34))

    def prompt(self) -> str:
        """What the tool in use asks for."""
        if self.mode == "calibrate":
            if len(self.clicks_px) < 2:
                return f"calibrate: click end {len(self.clicks_px) + 1} of 2 of the scale bar (Esc cancels)"
            return f"scale bar length in um: {self.text}_  (Enter sets it, Esc cancels)"
        n = len(self.clicks_px)
        return f"add a robot: click along the filament ({n} points); Enter adds it, Esc cancels"

    # -------------------------------------------------------------- input
    def handle_event(self, event: pygame.event.Event) -> bool:
        """While a tool is in use: take its keys and left clicks (True: consumed)."""
        if self.mode is None:
            return False
        if event.type == pygame.KEYDOWN:
            return self._tool_key(event)
        if event.type == pygame.MOUSEBUTTONDOWN and event.button == 1:
            w, h = self.app.view.size_px
            x, y = event.pos
            if 0 <= x < w and 0 <= y < h and not (self.mode == "calibrate" and len(self.clicks_px) >= 2):
                self.clicks_px.append((float(x), float(y)))
            return True
        return False

    def do(self, which: int) -> None:
        """Carry out action number ``which`` of :data:`ACTIONS` (a key of the table)."""
        action = ACTIONS[which]
        if action == "trace_by_hand":
            self._start("trace")
            return
        if self.background is None:
            self.app.message = "no background image: give --background IMAGE (or a scene with one)"
            return
        bg = self.background
        if action == "toggle_background":
            bg.visible = not bg.visible
            self.app.message = f"background {'shown' if bg.visible else 'hidden'}"
        elif action == "background_fainter":
            self.app.message = f"background opacity {bg.change_opacity(-OPACITY_STEP):.0%}"
        elif action == "background_stronger":
            self.app.message = f"background opacity {bg.change_opacity(OPACITY_STEP):.0%}"
        elif action == "calibrate":
            self._start("calibrate")

    def _start(self, mode: str) -> None:
        self.mode, self.clicks_px, self.text = mode, [], ""
        self.app.message = self.prompt()

    def _tool_key(self, event: pygame.event.Event) -> bool:
        if event.key == pygame.K_ESCAPE:
            self.mode = None
            self.app.message = "cancelled"
        elif event.key in (pygame.K_RETURN, pygame.K_KP_ENTER):
            self._finish()
        elif event.key == pygame.K_BACKSPACE:
            if self.mode == "calibrate" and len(self.clicks_px) >= 2:
                self.text = self.text[:-1]
            elif self.clicks_px:
                self.clicks_px.pop()
        elif self.mode == "calibrate" and len(self.clicks_px) >= 2:
            ch = getattr(event, "unicode", "")
            if ch and ch in "0123456789." and len(self.text) < 20:
                self.text += ch
        return True  # every key goes to the tool while it is in use

    def _finish(self) -> None:
        try:
            if self.mode == "calibrate":
                self.calibrate()
            else:
                self.add_robot()
        except InputError as err:
            self.app.message = f"error: {err}"
            return
        self.mode = None

    # -------------------------------------------------------------- results
    def calibrate(self) -> float:
        """Set um per px from the two clicks and the typed length; save it in the scene."""
        bg = self.background
        assert bg is not None
        if len(self.clicks_px) < 2:
            raise InputError("calibration", "", "click both ends of the scale bar first")
        try:
            length_um = float(self.text)
        except ValueError:
            raise InputError("calibration", "length", f"expected a length in um, got {self.text!r}") from None
        a, b = (bg.image_px(self.app.view, p) for p in self.clicks_px[:2])
        dist_px = float(np.hypot(*(a - b)))
        if not (length_um > 0 and dist_px >= 2):
            raise InputError(
                "calibration", "", "expected a length > 0 and two ends at least 2 image px apart"
            )
        s = length_um / dist_px
        bg.set_pixel_map(PixelMap(s, bg.grey.shape[0], bg.pixel_map.origin_um), "the sandbox's calibration")
        self._record_image()
        saved = self.save()
        where = f"; saved in {saved}" if saved is not None else ""
        self.app.message = f"calibrated: {s:.6g} um per px ({length_um:g} um over {dist_px:.1f} px){where}"
        return s

    def add_robot(self) -> RobotSpec:
        """A robot along the clicked points, added to the scene (its pushes replayed)."""
        from .session import Session

        pts = [self.app.view.to_um(p) for p in self.clicks_px]
        if len(pts) < 2:
            raise InputError("trace tool", "", "click at least 2 points along the filament")
        scene: Scene = self.app.session.recorded_scene()
        names = {r.name for r in scene.robots}
        name, n = "traced", 2
        while name in names:
            name, n = f"traced-{n}", n + 1
        robot = RobotSpec(name, tuple((float(x), float(y)) for x, y in pts))
        new = scene_from_dict(replace(scene, robots=(*scene.robots, robot)).to_dict(), "trace tool")
        new = replace(new, source=scene.source)
        app = self.app
        app.session = Session(new, engine=app.options.engine, apply_pushes=True, on_push=self.write_recovery)
        self._record_image()
        length = float(np.hypot(*np.diff(np.asarray(pts), axis=0).T).sum())
        app.message = f"added robot {name!r}: {len(pts)} points, {length:.4g} um (Ctrl+S saves it)"
        return robot

    def _record_image(self) -> None:
        """Put the background's path, scale and origin into the session's scene."""
        bg = self.background
        if bg is None:
            return
        session = self.app.session
        save_path = Path(self.app.save_path)
        session.scene = replace(
            session.scene, image=image_record(bg.path, save_path, bg.pixel_map, bg.size_px)
        )
