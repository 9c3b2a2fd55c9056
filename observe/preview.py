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
from dataclasses import dataclass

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


@dataclass(frozen=True)
class Mark:
    """One thing the preview draws, in image pixels (col, row); the sandbox's trace tool draws
    the same marks over its background (``sandbox/trace_marks.py``).

    Attributes:
        kind: ``robot``, ``scale bar``, ``label`` or ``rejected``.
        points_px: (n, 2) polyline; a box is its 5 corners, closed.
        text: the verdict written beside it ("" for none).
        text_px: where the text is anchored.
        anchor: Pillow's text anchor (``mm`` centred, ``lb`` / ``ls`` left on the baseline).
        colour: RGB.
        width: line width, px.
    """

    kind: str
    points_px: np.ndarray
    text: str
    text_px: tuple[float, float]
    anchor: str
    colour: tuple[int, int, int]
    width: int


def _box(top: float, left: float, bottom: float, right: float) -> np.ndarray:
    return np.array([(left, top), (right, top), (right, bottom), (left, bottom), (left, top)], float)


def marks(result: TraceResult, names: Sequence[str], um_per_px: float | None, um: str = "um") -> list[Mark]:
    """Every candidate of ``result`` as marks, drawn in this order: rejected ones (path and why),
    scale bars (box, length in px) with their labels' boxes, then robots (centreline, name and
    length: in ``um`` when ``um_per_px`` is known, else px)."""

    def length(px: float) -> str:
        return f"{px * um_per_px:.4g} {um}" if um_per_px else f"{px:.0f} px"

    out: list[Mark] = []
    for c in result.rejected:
        path = np.asarray(c.path_px, float).reshape(-1, 2)
        out.append(Mark("rejected", path, verdict(c), c.centroid_px, "mm", REJECTED, 1))
    for bar in result.bars:
        top, left, bottom, right = bar.box
        text = f"scale bar {bar.length_px:.1f} px"
        above = min([top, *(t for t, *_ in bar.labels)])  # written above its own label
        out.append(
            Mark(
                "scale bar",
                _box(top - 2, left - 2, bottom + 1, right + 1),
                text,
                (left, above - 4),
                "lb",
                BAR,
                1,
            )
        )
        for t, lft, b, r in bar.labels:
            out.append(Mark("label", _box(t - 1, lft - 1, b, r), "", (lft, t), "lb", LABEL, 1))
    for name, c in zip(names, result.filaments):
        line = np.asarray(c.centreline_px if c.centreline_px is not None else c.path_px, float)
        x, y = line[len(line) // 2]
        title = name if name == "robot" else f"robot {name}"
        out.append(Mark("robot", line, f"{title}: {length(c.length_px)}", (x + 6, y - 6), "ls", ROBOT, 2))
    return out


def _base(grey: np.ndarray) -> np.ndarray:
    lo, hi = np.percentile(grey, [0.5, 99.5])
    scaled = np.clip((grey - lo) / max(float(hi - lo), 1e-9), 0.0, 1.0)
    return np.repeat((scaled * 255).round().astype(np.uint8)[:, :, None], 3, axis=2)


def render_preview(
    grey: np.ndarray, result: TraceResult, names: Sequence[str], um_per_px: float | None
) -> np.ndarray:
    """The preview (rows, cols, 3) uint8 of ``grey`` (0..1) and its trace: :func:`marks` drawn
    with Pillow; ``names`` for the filaments in order."""
    from PIL import Image, ImageDraw, ImageFont

    img = Image.fromarray(_base(grey), "RGB")
    draw = ImageDraw.Draw(img)
    size = max(10, grey.shape[0] // 40)
    try:  # a font with the micro sign where there is one; Pillow's own has none
        font: ImageFont.FreeTypeFont | ImageFont.ImageFont = ImageFont.truetype("DejaVuSans.ttf", size)
        um = "µm"
    except OSError:
        font, um = ImageFont.load_default(size=size), "um"
    for m in marks(result, names, um_per_px, um):
        if len(m.points_px) >= 2:
            draw.line([tuple(p) for p in m.points_px], fill=m.colour, width=m.width)
        if m.text:
            draw.text(m.text_px, m.text, fill=m.colour, font=font, anchor=m.anchor)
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
