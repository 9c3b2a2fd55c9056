"""A :class:`draw.plot.Plot` painted with pygame and written as a PNG, atomically.

Lines, marks, grid, spines and ticks are painted at :data:`SUPERSAMPLE` times the canvas's size
and scaled down smoothly, which anti-aliases every edge alike (pygame's own anti-aliased lines
are one pixel wide, its wide lines are jagged); texts are drawn afterwards at the final size,
anti-aliased by the font, so they stay sharp. Same plot, same bytes: nothing depends on the
clock or the machine.
"""

from __future__ import annotations

import os

import numpy as np
import pygame

from sim_core.files import atomic_write_bytes

from .plot import GRID, INK, TICK_PT, Panel, Plot, Series, font

SUPERSAMPLE = 2
"""Painted this many times larger, then scaled down: edges smooth to half a pixel (3 looked the
same at 1.4 pt lines and cost 0.06 s more of CPU a summary: a 10-million-pixel canvas)."""
WHITE = (255, 255, 255)
SPINE_PT = 0.8
GRID_PT = 0.6


def paint(plot: Plot) -> pygame.Surface:
    """The plot on a new white surface of its size."""
    s = SUPERSAMPLE
    big = pygame.Surface((plot.width * s, plot.height * s))
    big.fill(WHITE)
    for panel in plot.panels:
        _paint_panel(big, plot, panel)
    for legend in plot.legends:
        for sample, _ in legend.entries:
            _paint_series(big, sample)
    surface = pygame.transform.smoothscale(big, (plot.width, plot.height))
    for t in plot.texts:
        image = font(t.size_px).render(t.text, True, t.colour)
        if t.turned:
            image = pygame.transform.rotate(image, 90)
        surface.blit(image, (round(t.box.x0), round(t.box.y0)))
    return surface


def _paint_panel(big: pygame.Surface, plot: Plot, panel: Panel) -> None:
    """Grid, data (clipped to the panel), spines and ticks of one panel, at the supersampled size."""
    s, box = SUPERSAMPLE, panel.box
    rect = pygame.Rect(round(box.x0 * s), round(box.y0 * s), round(box.width * s), round(box.height * s))
    grid_w = max(1, round(plot.px(GRID_PT) * s))
    xs = [float(x) for x in panel.to_px(panel.xticks, np.zeros(len(panel.xticks)))[:, 0] * s]
    ys = [float(y) for y in panel.to_px(np.zeros(len(panel.yticks)), panel.yticks)[:, 1] * s]
    if panel.bands:  # one pixel per colour, stretched over the box (nearest: no blend between bands)
        strip = pygame.image.frombytes(
            bytes(c for rgb in panel.bands for c in rgb), (len(panel.bands), 1), "RGB"
        )
        big.blit(pygame.transform.scale(strip, rect.size), rect.topleft)
    if panel.grid:
        for x in xs:
            pygame.draw.line(big, GRID, (x, rect.top), (x, rect.bottom), grid_w)
        for y in ys:
            pygame.draw.line(big, GRID, (rect.left, y), (rect.right, y), grid_w)
    big.set_clip(rect.inflate(2 * s, 2 * s))  # a mark on the edge shows whole
    for series in panel.series:
        _paint_series(big, series)
    big.set_clip(None)
    spine = max(1, round(plot.px(SPINE_PT) * s))
    pygame.draw.rect(big, INK, rect.inflate(spine, spine), spine)
    tick = plot.px(TICK_PT) * s
    for x in xs:
        pygame.draw.line(big, INK, (x, rect.bottom), (x, rect.bottom + tick), spine)
    for y in ys:
        pygame.draw.line(big, INK, (rect.left, y), (rect.left - tick, y), spine)


def _paint_series(big: pygame.Surface, series: Series) -> None:
    """A polyline with round joins (broken at NaN) and its marks, at the supersampled size."""
    s = SUPERSAMPLE
    xy = series.xy * s
    width = series.width * s
    if series.joined and width > 0:
        finite = np.isfinite(xy).all(axis=1)
        # Runs of finite points: a NaN value (a variant without a number) breaks the line.
        edges = np.flatnonzero(np.diff(np.concatenate([[0], finite.astype(np.int8), [0]])))
        for a, b in zip(edges[::2], edges[1::2]):
            dashes = [d * s for d in series.dashes] if series.dashes else None
            for part in _dashed(xy[a:b], *dashes) if dashes else [xy[a:b]]:
                run = [(float(x), float(y)) for x, y in part]
                if len(run) > 1:
                    pygame.draw.lines(big, series.colour, False, run, max(1, round(width)))
                if width >= 3:  # round joins and caps: no notch where two wide segments meet
                    for p in run:
                        pygame.draw.circle(big, series.colour, p, width / 2)
    if series.marker > 0:
        ring = series.marker * s * 0.1 + s if series.edge else 0.0
        for x, y in xy[np.isfinite(xy).all(axis=1)]:
            if series.edge:
                pygame.draw.circle(big, series.edge, (float(x), float(y)), series.marker * s + ring)
            pygame.draw.circle(big, series.colour, (float(x), float(y)), series.marker * s)


def _dashed(xy: np.ndarray, on: float, off: float) -> list[np.ndarray]:
    """The pieces of a polyline (pixels) that a dash pattern of ``on``, ``off`` pixels draws."""
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    out, start = [], 0.0
    while start < cum[-1]:
        end = min(start + on, float(cum[-1]))
        at = np.concatenate([[start], cum[(cum > start) & (cum < end)], [end]])
        out.append(np.column_stack([np.interp(at, cum, xy[:, 0]), np.interp(at, cum, xy[:, 1])]))
        start += on + off
    return out


def png_bytes(plot: Plot) -> bytes:
    """The painted plot as PNG bytes (in memory: a full disk is then Python's ``OSError`` naming
    the file, not SDL's bare error)."""
    surface = paint(plot)
    return png_encode(pygame.image.tobytes(surface, "RGB"), *surface.get_size())


def png_encode(rgb: bytes, width: int, height: int) -> bytes:
    """8-bit RGB rows as PNG bytes, by Pillow (compression level 3). pygame's own writer took
    0.07-0.09 s of CPU a sweep figure; Pillow at level 3 about 0.07 s for a file of 70 KB
    (measured on docs/img/sweep-summary.png: level 6 0.085 s for 61 KB, level 1 0.085 s)."""
    import io

    from PIL import Image

    buf = io.BytesIO()
    Image.frombytes("RGB", (width, height), rgb).save(buf, format="PNG", compress_level=3)
    return buf.getvalue()


def save_plot(plot: Plot, path: str | os.PathLike[str]) -> None:
    """Write the plot as the PNG ``path``, atomically (the one door every plot leaves by)."""
    atomic_write_bytes(path, png_bytes(plot))
