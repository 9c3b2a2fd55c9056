"""What the window shows each frame: the view of the chain, the status line and HUD, the help.

The view itself is drawn by :func:`draw.render.draw_frame` from a
:class:`draw.render.RenderFrame` that :meth:`Hud.render_frame` fills from
the state (a screenshot draws the same frame). Under the view, the status
line says what the model is doing and the last message; the HUD line gives
frame rate, engine time and, with a target, the live shape distance (um).
"""

from __future__ import annotations

import numpy as np
import pygame

from draw.render import TARGET, RenderFrame, draw_frame, draw_polyline, font
from sim_core.model import ACTIVE

from . import controls
from .image_tools import ImageTools
from .readout import cursor_text, hover_readout
from .state import STATUS_HEIGHT, PlaybackState, SessionState, ToolState, ViewState, Window
from .status_line import StatusLine
from .tools import draw_tools


def steps_per_frame_text(n: int) -> str:
    """How the HUD says the time steps taken per frame: ``1 step per frame``, ``8 steps per frame``."""
    return f"{n} step per frame" if n == 1 else f"{n} steps per frame"


class Hud:
    """Draws the sandbox's state into its window (it only reads the pieces it is given)."""

    def __init__(
        self,
        window: Window,
        view: ViewState,
        tools: ToolState,
        play: PlaybackState,
        live: SessionState,
        status: StatusLine,
        image_tools: ImageTools,
    ) -> None:
        self.window = window
        self.view = view
        self.tools = tools
        self.play = play
        self.live = live
        self.status = status
        self.image_tools = image_tools

    def shown_roles(self) -> np.ndarray:
        """Role codes shown now: the planned push playing, else the session's (live push or last)."""
        playback = self.play.playback
        if playback is not None and playback.run is not None:
            return playback.roles()  # type: ignore[return-value]
        return self.live.session.roles()

    def render_frame(self, roles: np.ndarray | None = None) -> RenderFrame:
        """What the view draws; ``roles`` if already classified this frame (it costs a pass)."""
        look = self.view
        s = self.live.session
        playback = self.play.playback
        play = playback if playback is not None and playback.run is not None else None
        paths = [p for p in s.current_paths() if len(p) >= 2] if look.show_path else []
        roles = self.shown_roles() if roles is None else roles
        ghosts = s.ghosts()
        if play is not None:  # the planned push playing: its paths, the shape before it
            paths = play.paths() if look.show_path else []
            ghosts = [*ghosts, play.before.positions]  # type: ignore[union-attr]
        return RenderFrame(
            positions=s.state.positions,
            robots=s.state.robots,
            roles=roles,
            pinned=s.state.pinned,
            paths=paths,
            ghosts=ghosts if look.show_ghosts else [],
            target=self._first_target() if look.show_target else None,
            hover=look.hover,
            title=f"{s.scene.name}  ({s.params.reading}, \u03b1 = {s.params.alpha:g})",
        )

    def _first_target(self) -> np.ndarray | None:
        if self.live.targets is None:
            return None
        return next(iter(self.live.targets.targets.values()))

    def draw(self) -> None:
        """The whole window: view, extra targets, status bar, help overlay, panel."""
        screen, look, view = self.window.screen, self.view, self.view.view
        screen.fill((255, 255, 255))
        area = screen.subsurface(pygame.Rect((0, 0), view.size_px))
        roles = self.shown_roles()  # once per frame: the view and the HUD both show it
        draw_frame(area, view, self.render_frame(roles), underlay=self.image_tools.underlay)
        self.image_tools.draw_overlay(area)
        self.live.rod_ghost.draw(area, view)
        draw_tools(area, view, self.tools)
        targets = self.live.targets
        if targets is not None and look.show_target:
            # RenderFrame holds one target; the other robots' targets are drawn the same way here.
            for extra in list(targets.targets.values())[1:]:
                draw_polyline(area, view, extra, TARGET, 3)
        self._draw_status(roles)
        if look.help_visible:
            self._draw_help(area)
        else:
            look.help_rows = []
        if look.show_ui:
            self.window.manager.draw_ui(screen)

    def status_lines(self, roles: np.ndarray | None = None) -> tuple[str, str]:
        """The status line and the HUD line shown under the view (``roles`` as in render_frame)."""
        play = self.play
        s = self.live.session
        roles = self.shown_roles() if roles is None else roles
        state = s.status()
        push_steps = s.push_steps()
        if play.planner is not None:
            state = f"{play.planner.progress_text()} (from {play.planner.origin}; Esc cancels)"
        elif play.playback is not None:
            state = play.playback.status()
            if play.playback.run is not None:
                push_steps = play.playback.run.steps
        active = int(np.count_nonzero(roles == ACTIVE))
        if play.paused:
            state = f"PAUSED - {state}"
        hud = (
            f"FPS {play.fps:.0f} | points {len(s.state.positions)} | active {active} | "
            f"push steps {push_steps} | engine {play.engine_ms:.1f} ms/frame | "
            f"{steps_per_frame_text(play.steps_per_frame)} | pushes {len(s.history)}"
        )
        if self.live.targets is not None:
            d = self.live.targets.distance(s.state)
            hud += f" | target: mean {d.mean_um:.2f} \u00b5m ({d.mean_pct:.1f} %), max {d.max_um:.1f} \u00b5m"
        message = self.status.text
        return state + (f"  -  {message}" if message else ""), hud

    def _draw_status(self, roles: np.ndarray) -> None:
        screen = self.window.screen
        h = self.window.size[1]
        bar = pygame.Rect(0, h - STATUS_HEIGHT, self.view.view.size_px[0], STATUS_HEIGHT)
        screen.fill((235, 235, 232), bar)
        line, hud = self.status_lines(roles)
        f = font(19)
        screen.blit(f.render(line[:200], True, (20, 20, 20)), (8, bar.top + 4))
        screen.blit(f.render(hud, True, (70, 70, 70)), (8, bar.top + 24))
        screen.blit(f.render(self.inspect_line(roles), True, (20, 40, 90)), (8, bar.top + 44))

    def inspect_line(self, roles: np.ndarray | None = None) -> str:
        """The third line: the cursor's position (µm) and the readout of the point under it."""
        roles = self.shown_roles() if roles is None else roles
        parts = [cursor_text(self.view)]
        point = hover_readout(self.view.hover, self.live.session, roles)
        if point is not None:
            parts.append(point.text())
        if self.tools.ruler is not None:
            parts.append(f"ruler {self.tools.ruler.text()} (Backspace removes)")
        return "  |  ".join(p for p in parts if p)

    def _draw_help(self, area: pygame.Surface) -> None:
        rows = controls.help_lines()
        line_h = max(12, min(21, (area.get_height() - 50) // len(rows)))  # all rows fit the view
        f = font(line_h - 1)
        key_w = max(f.size(t)[0] for t, _ in rows) + 24
        box = pygame.Rect(0, 0, key_w + max(f.size(d)[0] for _, d in rows) + 30, line_h * len(rows) + 50)
        box.center = area.get_rect().center
        shade = pygame.Surface(box.size, pygame.SRCALPHA)
        shade.fill((255, 255, 255, 235))
        area.blit(shade, box.topleft)
        pygame.draw.rect(area, (120, 120, 120), box, 1)
        area.blit(
            font(24).render("Keys and mouse (H or F1 closes)", True, (20, 20, 20)),
            (box.left + 12, box.top + 8),
        )
        y = box.top + 36
        for trigger, description in rows:
            area.blit(f.render(trigger, True, (150, 30, 30)), (box.left + 12, y))
            area.blit(f.render(description, True, (30, 30, 30)), (box.left + 12 + key_w, y))
            y += line_h
        self.view.help_rows = rows
