"""Turning traced filaments into robots, and the messages that list candidates."""

from __future__ import annotations

from sim_core import InputError

from .pixels import PixelMap
from .trace import Candidate, TraceResult, position_names


def describe(c: Candidate, pixel_map: PixelMap | None = None) -> str:
    """``length 231 px (115 um) at (160, 120) px`` for one candidate."""
    x, y = c.centroid_px
    text = f"length {c.length_px:.0f} px"
    if pixel_map is not None:
        text += f" ({c.length_px * pixel_map.um_per_px:.4g} um)"
    return text + f" at ({x:.0f}, {y:.0f}) px"


def listing(cands: list[Candidate], pixel_map: PixelMap | None = None) -> str:
    """``1: length ... at ...; 2: ...``"""
    return "; ".join(f"{k + 1}: {describe(c, pixel_map)}" for k, c in enumerate(cands))


def require_filaments(result: TraceResult, where: str) -> None:
    """Raise :class:`InputError` (naming the largest rejected regions) when nothing was found."""
    if result.filaments:
        return
    if not result.rejected:
        raise InputError(
            where, "", "no filament found: nothing stands out from the background (blank or noise)"
        )
    best = max(result.rejected, key=lambda c: c.contrast)
    big = sorted(result.rejected, key=lambda c: -c.length_px)[:3]
    why = "; ".join(f"{describe(c)}: {c.reason}" for c in big)
    raise InputError(
        where,
        "",
        f"no filament found among {len(result.rejected)} region(s): the best candidate's contrast-to-noise"
        f" is {best.contrast:.2g} ({describe(best)}: {best.reason}; largest: {why})",
    )


def pick(
    result: TraceResult, where: str, number: int | None, one: bool, pixel_map: PixelMap
) -> list[Candidate]:
    """The filaments to use: all, the ``number``-th (1-based, left to right), or exactly one."""
    require_filaments(result, where)
    fil = result.filaments
    if number is not None:
        if not 1 <= number <= len(fil):
            raise InputError(
                where,
                "--pick",
                f"expected 1..{len(fil)} (filaments left to right: {listing(fil, pixel_map)}), got {number}",
            )
        return [fil[number - 1]]
    if one and len(fil) > 1:
        raise InputError(
            where, "", f"{len(fil)} filaments where one is needed: {listing(fil, pixel_map)}; give --pick N"
        )
    return fil


def robot_names(count: int) -> list[str]:
    """Names of ``count`` robots traced left to right (see :func:`observe.trace.position_names`)."""
    return position_names(count)
