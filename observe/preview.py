"""``trace --preview PNG``: the image with every candidate drawn and labelled with its verdict.

A user sees at a glance whether to trust the scene: each robot's centreline
and its name and length (um), each scale bar's box and length (px), each
text label's box, and each rejected candidate's path with why (too short,
too faint, artefact). Drawn with Pillow on an 8-bit RGB copy of the image
(stretched between its 0.5 and 99.5 percentiles), colours from the
Okabe-Ito palette (colour-blind safe); written atomically.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from sim_core.files import atomic_write_with

from .trace import Candidate, TraceResult

ROBOT = (0, 158, 115)  # bluish green
BAR = (230, 159, 0)  # orange
LABEL = (86, 180, 233)  # sky blue
REJECTED = (213, 94, 0)  # vermillion


def verdict(c: Candidate) -> str:
    """A rejected candidate's verdict in a word or two: too short, too faint or artefact (what)."""
    if c.reason.startswith("shorter"):
        return "too short"
    if c.reason.startswith("too faint"):
        return "too faint"
    if "aspect" in c.reason:
        return "artefact (round)"
    if "full scale" in c.reason:
        return "artefact (overlay)"
    if "border" in c.reason:
        return "artefact (border)"
    return "rejected"


def _base(grey: np.ndarray) -> np.ndarray:
    lo, hi = np.percentile(grey, [0.5, 99.5])
    scaled = np.clip((grey - lo) / max(float(hi - lo), 1e-9), 0.0, 1.0)
    return np.repeat((scaled * 255).round().astype(np.uint8)[:, :, None], 3, axis=2)


def render_preview(
    grey: np.ndarray, result: TraceResult, names: Sequence[str], um_per_px: float | None
) -> np.ndarray:
    """The preview (rows, cols, 3) uint8 of ``grey`` (0..1) and its trace; ``names`` for the
    filaments in order; lengths in um when ``um_per_px`` is known, else px."""
    from PIL import Image, ImageDraw, ImageFont

    img = Image.fromarray(_base(grey), "RGB")
    draw = ImageDraw.Draw(img)
    size = max(10, grey.shape[0] // 40)
    try:  # a font with the micro sign where there is one; Pillow's own has none
        font: ImageFont.FreeTypeFont | ImageFont.ImageFont = ImageFont.truetype("DejaVuSans.ttf", size)
        um = "µm"
    except OSError:
        font, um = ImageFont.load_default(size=size), "um"

    def length(px: float) -> str:
        return f"{px * um_per_px:.4g} {um}" if um_per_px else f"{px:.0f} px"

    for c in result.rejected:
        if len(c.path_px) >= 2:
            draw.line([tuple(p) for p in c.path_px], fill=REJECTED, width=1)
        draw.text(c.centroid_px, verdict(c), fill=REJECTED, font=font, anchor="mm")
    for bar in result.bars:
        top, left, bottom, right = bar.box
        draw.rectangle((left - 2, top - 2, right + 1, bottom + 1), outline=BAR, width=1)
        for t, lft, b, r in bar.labels:
            draw.rectangle((lft - 1, t - 1, r, b), outline=LABEL, width=1)
        draw.text((left, top - 4), f"scale bar {bar.length_px:.1f} px", fill=BAR, font=font, anchor="lb")
    for name, c in zip(names, result.filaments):
        line = c.centreline_px if c.centreline_px is not None else c.path_px
        draw.line([tuple(p) for p in line], fill=ROBOT, width=2)
        x, y = line[len(line) // 2]
        title = name if name == "robot" else f"robot {name}"
        draw.text((x + 6, y - 6), f"{title}: {length(c.length_px)}", fill=ROBOT, font=font, anchor="ls")
    return np.asarray(img)


def write_preview(
    path: str | os.PathLike[str],
    grey: np.ndarray,
    result: TraceResult,
    names: Sequence[str],
    um_per_px: float | None,
) -> None:
    """:func:`render_preview` written to ``path`` as a PNG, atomically."""
    import imageio.v3 as iio

    picture = render_preview(grey, result, names, um_per_px)
    atomic_write_with(path, lambda tmp: iio.imwrite(tmp, picture, extension=".png"))
