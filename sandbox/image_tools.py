"""The sandbox's micrograph tools: the background image, scale calibration, tracing by hand.

Keys (rows of :data:`sandbox.controls.TABLE` whose handlers are this module's,
listed by :meth:`ImageTools.handlers`; while a tool is in use it takes every
key and left click first):

- ``B``: show or hide the background image; ``,`` / ``.``: its opacity down / up.
- ``C``: calibrate: click both ends of the image's scale bar, type its length
  in um, Enter. The um per px is set, and saved in the scene's ``image``
  record (the sandbox's save file, at once).
- ``A``: add a robot by hand: click along the filament, Enter adds the robot
  (Backspace drops the last click, Esc cancels). Over a background, the tool
  first shows what ``trace`` finds there, each candidate with its verdict
  (:mod:`sandbox.trace_marks`, the marks of ``trace --preview``).

The image comes from ``--background IMAGE`` or the scene's recorded image;
it is drawn beneath the chain (:func:`draw.render.draw_frame`'s underlay). A
video plays in step with the model's time (the steps of the finished pushes
and of the one running: a drag, or a plan's visible playback).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import TYPE_CHECKING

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
from .options import AppOptions
from .saving import Saver
from .session import Session
from .state import FileState, PlaybackState, SessionState, ViewState, model_steps
from .status_line import StatusLine
from .trace_marks import draw_marks, shown_grey, summary, trace_marks

if TYPE_CHECKING:
    from observe.preview import Mark

MARK = (255, 200, 0)


class ImageTools:
    """Background, calibration and hand tracing for the sandbox's open scene.

    The background changes with each scene (:meth:`load`); ``saver`` writes
    the session when a calibration is set, and the recovery file after each push
    of a session the trace tool makes.
    """

    def __init__(
        self,
        view: ViewState,
        live: SessionState,
        play: PlaybackState,
        paths: FileState,
        status: StatusLine,
        options: AppOptions,
        saver: Saver,
    ) -> None:
        self.view = view
        self.live = live
        self.play = play
        self.paths = paths
        self.status = status
        self.options = options
        self.saver = saver
        self.background: Background | None = None
        self.mode: str | None = None
        self.clicks_px: list[tuple[float, float]] = []  # screen positions of this tool's clicks
        self.text = ""
        self.marks: list[Mark] = []  # the trace tool's candidates with their verdicts (image px)

    def load(self, scene: Scene) -> None:
        """The background for a scene just opened: ``--background`` or the scene's recorded image.

        A bad ``--background`` raises :class:`InputError`; a recorded image that is
        missing is only reported on the status line (the scene still opens). A tool
        in use is put away.
        """
        self.mode, self.clicks_px, self.text = None, [], ""
        path, um_per_px = self.options.background, self.options.um_per_px
        self.background = None
        if path is not None:
            self.background = Background.load(path, scene, um_per_px)
            return
        recorded = recorded_image_path(scene)
        if recorded is not None:
            try:
                self.background = Background.load(recorded, scene, um_per_px)
            except InputError as err:
                self.status.say(f"background not shown: {err}")

    def handlers(self) -> dict[str, Callable[[], None]]:
        """The handlers of this module's rows of :data:`sandbox.controls.TABLE`, by name."""
        return {
            "toggle_background": self.toggle_background,
            "background_fainter": self.background_fainter,
            "background_stronger": self.background_stronger,
            "start_calibration": self.start_calibration,
            "start_trace": self.start_trace,
        }

    # -------------------------------------------------------------- drawing
    def underlay(self, surface: pygame.Surface, view: View) -> None:
        """Draw the background image (beneath the chain); a video at the model's time."""
        if self.background is not None:
            self.background.show_time(self.model_time_s())
            self.background.draw(surface, view)

    def model_time_s(self) -> float:
        """Time steps taken since the scene's start (finished pushes and the one running) times dt_s."""
        return model_steps(self.live, self.play) * self.live.session.params.dt_s

    def draw_overlay(self, surface: pygame.Surface) -> None:
        """The clicks of the tool in use and its prompt."""
        if self.mode is None:
            return
        bg = self.background
        if self.mode == "trace" and self.marks and bg is not None and bg.visible:
            draw_marks(surface, self.marks, bg.pixel_map, self.view.view)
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
            x, y = event.pos
            if self.view.in_view((x, y)) and not (self.mode == "calibrate" and len(self.clicks_px) >= 2):
                self.clicks_px.append((float(x), float(y)))
            return True
        return False

    # -------------------------------------------------------------- the table's handlers
    def start_trace(self) -> None:
        """``A``: click along the filament, Enter adds a robot there; over a background, what
        ``trace`` finds there is shown with its verdicts meanwhile."""
        self._start("trace")
        bg = self.background
        if bg is not None:
            self.marks = trace_marks(shown_grey(bg), bg.pixel_map)
            self.status.say(f"{summary(self.marks)}; {self.prompt()}")

    def start_calibration(self) -> None:
        """``C``: click the scale bar's ends, type its length in um, Enter."""
        if self._need_background() is not None:
            self._start("calibrate")

    def toggle_background(self) -> None:
        bg = self._need_background()
        if bg is not None:
            bg.visible = not bg.visible
            self.status.say(f"background {'shown' if bg.visible else 'hidden'}")

    def background_fainter(self) -> None:
        bg = self._need_background()
        if bg is not None:
            self.status.say(f"background opacity {bg.change_opacity(-OPACITY_STEP):.0%}")

    def background_stronger(self) -> None:
        bg = self._need_background()
        if bg is not None:
            self.status.say(f"background opacity {bg.change_opacity(OPACITY_STEP):.0%}")

    def _need_background(self) -> Background | None:
        """The background, or None after saying on the status line that there is none."""
        if self.background is None:
            self.status.say("no background image: give --background IMAGE (or a scene with one)")
        return self.background

    def _start(self, mode: str) -> None:
        self.mode, self.clicks_px, self.text, self.marks = mode, [], "", []
        self.status.say(self.prompt())

    def _tool_key(self, event: pygame.event.Event) -> bool:
        if event.key == pygame.K_ESCAPE:
            self.mode = None
            self.status.say("cancelled")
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
                self.finish_calibration()
            else:
                self.add_robot()
        except InputError as err:
            self.status.say(f"error: {err}")
            return
        self.mode = None

    # -------------------------------------------------------------- results
    def finish_calibration(self) -> float:
        """Set um per px from the two clicks and the typed length; save it in the scene."""
        bg = self.background
        assert bg is not None
        if len(self.clicks_px) < 2:
            raise InputError("calibration", "", "click both ends of the scale bar first")
        try:
            length_um = float(self.text)
        except ValueError:
            raise InputError("calibration", "length", f"expected a length in um, got {self.text!r}") from None
        a, b = (bg.image_px(self.view.view, p) for p in self.clicks_px[:2])
        dist_px = float(np.hypot(*(a - b)))
        if not (length_um > 0 and dist_px >= 2):
            raise InputError(
                "calibration", "", "expected a length > 0 and two ends at least 2 image px apart"
            )
        s = length_um / dist_px
        bg.set_pixel_map(PixelMap(s, bg.grey.shape[0], bg.pixel_map.origin_um), "the sandbox's calibration")
        self._record_image()
        saved = self.saver.save()
        where = f"; saved in {saved}" if saved is not None else ""
        self.status.say(f"calibrated: {s:.6g} um per px ({length_um:g} um over {dist_px:.1f} px){where}")
        return s

    def add_robot(self) -> RobotSpec:
        """A robot along the clicked points, added to the scene (its pushes replayed)."""
        pts = [self.view.view.to_um(p) for p in self.clicks_px]
        if len(pts) < 2:
            raise InputError("trace tool", "", "click at least 2 points along the filament")
        scene: Scene = self.live.session.recorded_scene()
        names = {r.name for r in scene.robots}
        name, n = "traced", 2
        while name in names:
            name, n = f"traced-{n}", n + 1
        robot = RobotSpec(name, tuple((float(x), float(y)) for x, y in pts))
        new = scene_from_dict(replace(scene, robots=(*scene.robots, robot)).to_dict(), "trace tool")
        new = replace(new, source=scene.source)
        self.live.session = Session(
            new, engine=self.options.engine, apply_pushes=True, on_push=self.saver.write_recovery
        )
        self._record_image()
        length = float(np.hypot(*np.diff(np.asarray(pts), axis=0).T).sum())
        self.status.say(f"added robot {name!r}: {len(pts)} points, {length:.4g} um (Ctrl+S saves it)")
        return robot

    def _record_image(self) -> None:
        """Put the background's path, scale and origin into the session's scene."""
        bg = self.background
        if bg is None:
            return
        session = self.live.session
        session.scene = replace(
            session.scene, image=image_record(bg.path, self.paths.save_path, bg.pixel_map, bg.size_px)
        )
