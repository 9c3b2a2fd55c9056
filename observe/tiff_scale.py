"""The pixel size and frame interval a TIFF file states in its tags.

Two ways are read, in this order:

1. ImageJ (and Fiji, and microscope software writing ImageJ hyperstacks):
   the ``ImageDescription`` holds ``unit=micron`` (or um, nm, mm, cm, m)
   and ``XResolution`` is pixels per that unit; ``finterval`` is the time
   between frames in seconds.
2. The TIFF standard: ``XResolution`` pixels per ``ResolutionUnit``
   (2 = inch, 3 = centimetre). A resolution of 72 or 96 pixels per inch is
   the default of image editors, not a measurement, and is ignored, as is
   unit 1 (no unit).

Only ``XResolution`` is used (square pixels); a ``YResolution`` that
differs by more than 1 % is an error rather than a silent guess.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from sim_core import InputError

UNIT_UM = {
    "micron": 1.0,
    "microns": 1.0,
    "um": 1.0,
    "µm": 1.0,
    "\\u00b5m": 1.0,
    "nm": 1e-3,
    "mm": 1e3,
    "cm": 1e4,
    "m": 1e6,
}
"""Micrometres per ImageJ length unit (lower case)."""

RESOLUTION_UNIT_UM = {2: 25_400.0, 3: 10_000.0}
"""Micrometres per TIFF ResolutionUnit (2 inch, 3 centimetre)."""

EDITOR_DPI = (72.0, 96.0)
"""Pixels per inch that image editors write by default; not a scale."""


@dataclass(frozen=True)
class TiffScale:
    """What the tags say: um per px (None if nothing usable) and seconds per frame."""

    um_per_px: float | None
    frame_interval_s: float | None
    source: str


def _rational(value: Any) -> float | None:
    try:
        if isinstance(value, tuple):
            num, den = value
            return float(num) / float(den) if den else None
        return float(value)
    except (TypeError, ValueError):
        return None


def scale_from_tags(page: Any, imagej: dict[str, Any] | None, where: str) -> TiffScale:
    """Read the scale from a tifffile page and its ImageJ metadata (see the module docstring)."""
    tags = page.tags
    xres = _rational(tags["XResolution"].value) if "XResolution" in tags else None
    yres = _rational(tags["YResolution"].value) if "YResolution" in tags else None
    interval = None
    if imagej:
        fi = imagej.get("finterval")
        if isinstance(fi, (int, float)) and fi > 0:
            interval = float(fi)
    if not xres or xres <= 0:
        return TiffScale(None, interval, "none")
    if yres and abs(yres - xres) > 0.01 * xres:
        raise InputError(
            where,
            "XResolution/YResolution",
            f"expected square pixels, got {xres:g} and {yres:g} px per unit; give --um-per-px",
        )
    unit = str(imagej.get("unit", "")).strip().lower() if imagej else ""
    if unit in UNIT_UM:
        return TiffScale(UNIT_UM[unit] / xres, interval, f"ImageJ tags ({xres:g} px per {unit})")
    res_unit = int(tags["ResolutionUnit"].value) if "ResolutionUnit" in tags else 2
    if res_unit in RESOLUTION_UNIT_UM:
        if res_unit == 2 and any(abs(xres - d) < 1e-6 for d in EDITOR_DPI):
            return TiffScale(None, interval, "none")
        name = "inch" if res_unit == 2 else "cm"
        return TiffScale(RESOLUTION_UNIT_UM[res_unit] / xres, interval, f"TIFF tags ({xres:g} px per {name})")
    return TiffScale(None, interval, "none")
