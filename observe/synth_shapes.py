"""Analytic centrelines (px, (col, row), row down) of the shapes real experiments make, for
:func:`observe.synth.render`: the paper's letters, curls, loops, crossings.

Every function returns the exact centreline(s) sampled every ``STEP_PX`` or finer, so a
test's truth is the formula, never a trace. Angles are counter-clockwise on screen from +x,
as in :func:`observe.synth.arc`.
"""

from __future__ import annotations

import math

import numpy as np

from .synth import arc, dense

STEP_PX = 0.5


def _join(*parts: np.ndarray) -> np.ndarray:
    """Pieces that meet end to start as one polyline every ``STEP_PX`` (shared points once)."""
    out = [dense(parts[0], STEP_PX)]
    for p in parts[1:]:
        out.append(dense(p, STEP_PX)[1:])
    return np.vstack(out)


def letter_p(x: float, top: float, height: float, bowl: float) -> np.ndarray:
    """The letter P as one filament: up the stem from ``(x, top + height)`` to ``(x, top)``,
    right, round a half circle of diameter ``bowl`` and back left to end *on the stem*
    at ``(x, top + bowl)`` (the P's end touching its stem)."""
    r = bowl / 2
    straight = max(r, 0.4 * bowl)
    stem = np.array([[x, top + height], [x, top]])
    over = np.array([[x, top], [x + straight, top]])
    round_ = arc((x + straight, top + r), r, 90.0, -90.0)
    back = np.array([[x + straight, top + bowl], [x, top + bowl]])
    return _join(stem, over, round_, back)


def letter_u(x: float, top: float, height: float, span: float) -> np.ndarray:
    """The letter U: down from ``(x, top)``, a half circle of diameter ``span``, up to the top."""
    r = span / 2
    bottom = top + height - r
    down = np.array([[x, top], [x, bottom]])
    round_ = arc((x + r, bottom), r, 180.0, 360.0)
    up = np.array([[x + span, bottom], [x + span, top]])
    return _join(down, round_, up)


def letter_k(x: float, top: float, height: float, reach: float) -> list[np.ndarray]:
    """The letter K as two filaments: the stem, and a chevron whose corner lies on the stem's
    middle (its arms reach ``reach`` px right of the stem)."""
    stem = _join(np.array([[x, top], [x, top + height]]))
    chevron = _join(
        np.array([[x + reach, top], [x, top + height / 2]]),
        np.array([[x, top + height / 2], [x + reach, top + height]]),
    )
    return [stem, chevron]


def j_hook(x: float, top: float, stem: float, radius: float, curl_deg: float) -> np.ndarray:
    """A J: down a straight stem of ``stem`` px from ``(x, top)``, then curling left and back up
    round a circle of ``radius`` by ``curl_deg`` degrees (over 180: the tip points back along
    the stem)."""
    straight = np.array([[x, top], [x, top + stem]])
    hook = arc((x - radius, top + stem), radius, 0.0, -curl_deg)
    return _join(straight, hook)


def hairpin(x: float, top: float, leg: float, gap: float) -> np.ndarray:
    """Two parallel legs ``gap`` px apart (centre to centre) joined by a half circle at the bottom."""
    r = gap / 2
    down = np.array([[x, top], [x, top + leg]])
    round_ = arc((x + r, top + leg), r, 180.0, 360.0)
    up = np.array([[x + gap, top + leg], [x + gap, top]])
    return _join(down, round_, up)


def spiral(centre: tuple[float, float], r0: float, pitch: float, turns: float) -> np.ndarray:
    """An Archimedean spiral from radius ``r0`` outwards, ``pitch`` px further each turn."""
    n = max(200, int(turns * 2 * math.pi * (r0 + pitch * turns) / 0.25))
    th = np.linspace(0.0, 2 * math.pi * turns, n)
    r = r0 + pitch * th / (2 * math.pi)
    return np.column_stack((centre[0] + r * np.cos(th), centre[1] - r * np.sin(th)))


def loop(start: tuple[float, float], advance: float, radius: float, spread: float = 1.0) -> np.ndarray:
    """A filament that crosses itself once: a trochoid ``x = advance t - radius sin t``,
    ``y = -radius cos t`` for ``t`` from ``-spread`` to ``2 pi + spread`` (``radius > advance``)."""
    t = np.linspace(-spread, 2 * math.pi + spread, 4000)
    x = start[0] + advance * (t + spread) - radius * np.sin(t)
    y = start[1] - radius * np.cos(t)
    return np.column_stack((x, y))


def crossing(centre: tuple[float, float], length: float, angle_deg: float) -> list[np.ndarray]:
    """Two straight filaments of ``length`` px crossing at their middles at ``angle_deg``,
    placed symmetric about the horizontal."""
    out = []
    for a in (angle_deg / 2, -angle_deg / 2):
        d = 0.5 * length * np.array([math.cos(math.radians(a)), -math.sin(math.radians(a))])
        out.append(_join(np.array([np.asarray(centre) - d, np.asarray(centre) + d])))
    return out


def clip_to_image(line: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """The part of a centreline inside the outermost pixel centres of an image (rows, cols): the
    truth a trace can see of a filament leaving the image (one crossing of the border)."""
    rows, cols = shape
    p = dense(line, 0.05)
    inside = (p[:, 0] >= 0) & (p[:, 0] <= cols - 1) & (p[:, 1] >= 0) & (p[:, 1] <= rows - 1)
    return p[inside]
