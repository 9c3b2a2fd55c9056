"""Synthetic micrographs and videos of filaments whose centreline is known exactly.

The project ships no one's microscopy. Tests, benchmarks and the README's
worked example use images made here instead, from an analytic centreline
(or a model prediction) in pixel coordinates, so the truth a test compares
with never comes from the reading being tested.

How an image is made (:func:`render`), in the order a microscope would:

1. **Filament**: the centreline is sampled every 0.1 px and each sample's
   share of brightness is spread onto its four neighbouring pixels
   (bilinear), which keeps the brightness-weighted centre exactly on the
   line; blurring that with a Gaussian of ``sigma = hypot(width_px / 2.355,
   psf_sigma_px)`` gives a filament of that full width at half maximum,
   seen through a Gaussian point-spread function. Peak value 1 on the line.
2. **Debris**: out-of-focus round blobs (Gaussian, sigma 4-10 px) and
   in-focus specks (1-2 px), at seeded random places away from the filament
   and the scale bar (debris touching the bar would merge with it into one
   region, which the tracer's overlay rule does not always reject).
3. **Uneven illumination**: the picture is multiplied by a smooth field
   (a linear ramp plus a vignette), ``1 +- illumination``.
4. **Camera**: bright-on-dark ``background + contrast * signal`` or
   dark-on-bright ``background - contrast * signal``; shot noise (Poisson,
   ``full_well`` photo-electrons at full scale) and read noise (Gaussian,
   ``read_noise`` of full scale); quantised to 8 or 16 bits.
5. **Scale bar**: a solid bar of ``scale_bar_um`` in a corner (``bar_corner``;
   :func:`free_corner` finds one the filament keeps out of) with its length
   written above, burned in at full scale (white on dark
   images, black on bright ones) as microscope software does.

Writers: :func:`write_png`, :func:`write_tiff` (scale in ImageJ tags or
standard resolution tags, or none), :func:`write_mp4`, :func:`write_tiff_stack`.
Everything is seeded: the same arguments give the same pixels.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from sim_core.files import atomic_write_with

SAMPLE_STEP_PX = 0.1


@dataclass(frozen=True)
class Look:
    """How the picture looks (see the module docstring for each step).

    Attributes:
        width_px: filament full width at half maximum before the PSF, px.
        psf_sigma_px: Gaussian point-spread function sigma, px.
        bright: True for a bright filament on a dark ground, False for dark on bright.
        background: ground level, share of full scale.
        contrast: filament peak minus ground, share of full scale.
        illumination: amplitude of the uneven illumination (0 = flat).
        full_well: photo-electrons at full scale (shot noise); 0 = no shot noise.
        read_noise: read noise sigma, share of full scale.
        debris: number of out-of-focus blobs; as many in-focus specks.
        scale_bar_um: length of the burned-in scale bar, um (0 = none).
        bits: 8 or 16.
        bar_corner: where the scale bar goes: "br", "bl", "tr" or "tl" (bottom/top, right/left).
        vignette: radial fall-off of the light: the corners get ``1 - vignette`` of the centre's
            (0 = none; 0.7 puts the corners at 0.3 of the centre).
        ramp: a linear lighting ramp left to right, ``1 - ramp / 2`` to ``1 + ramp / 2``.
        halo: a phase-contrast halo: a ring of the opposite polarity around the filament, the
            filament's brightness spread three times as wide less the filament, times ``halo``
            (0 = none; at 1 and the default width the ring peaks at 0.17 of the filament's
            peak, 3 px from the line).
        bar_level: the scale bar's grey level, share of full scale (None: full scale).
        bar_label: False draws the bar without its text.
        bar_before_noise: True burns the bar (and text) in before the noise, so it is noisy.
    """

    width_px: float = 3.0
    psf_sigma_px: float = 1.0
    bright: bool = True
    background: float = 0.15
    contrast: float = 0.5
    illumination: float = 0.2
    full_well: float = 2000.0
    read_noise: float = 0.01
    debris: int = 6
    scale_bar_um: float = 10.0
    bits: int = 8
    bar_corner: str = "br"
    vignette: float = 0.0
    ramp: float = 0.0
    halo: float = 0.0
    bar_level: float | None = None
    bar_label: bool = True
    bar_before_noise: bool = False


def faint(cnr: float, contrast: float = 0.2, **kw: object) -> Look:
    """A :class:`Look` whose filament peak is ``cnr`` times the ground's noise sigma.

    Contrast-to-noise ratio here: filament peak minus ground (``contrast``, share of full
    scale) over the noise's standard deviation per pixel. Read noise only (``full_well`` 0),
    so the noise is the same everywhere and the ratio exact; flat light unless ``kw`` says.
    """
    opts: dict = {"illumination": 0.0, "debris": 0, "scale_bar_um": 0.0, "bits": 16, **kw}
    return Look(contrast=contrast, full_well=0.0, read_noise=contrast / cnr, **opts)


def dense(polyline_px: np.ndarray, step: float = SAMPLE_STEP_PX) -> np.ndarray:
    """Points every ``step`` px along a polyline (n, 2) px, both ends included."""
    p = np.asarray(polyline_px, dtype=np.float64).reshape(-1, 2)
    seg = np.hypot(*np.diff(p, axis=0).T)
    cum = np.concatenate(([0.0], np.cumsum(seg)))
    n = max(2, math.ceil(cum[-1] / step) + 1)
    s = np.linspace(0.0, cum[-1], n)
    return np.column_stack((np.interp(s, cum, p[:, 0]), np.interp(s, cum, p[:, 1])))


def filament_signal(shape: tuple[int, int], centrelines_px: Sequence[np.ndarray], look: Look) -> np.ndarray:
    """Step 1 only: the blurred filament(s), peak 1 on the line, (rows, cols) float64."""
    from scipy.ndimage import gaussian_filter

    rows, cols = shape
    acc = np.zeros((rows + 2, cols + 2), dtype=np.float64)
    for line in centrelines_px:
        pts = dense(line)
        x, y = pts[:, 0] + 1, pts[:, 1] + 1  # one pixel of padding so neighbours exist
        keep = (x >= 0) & (y >= 0) & (x < cols + 1) & (y < rows + 1)
        x, y = x[keep], y[keep]
        x0, y0 = np.floor(x).astype(np.intp), np.floor(y).astype(np.intp)
        fx, fy = x - x0, y - y0
        w = SAMPLE_STEP_PX
        np.add.at(acc, (y0, x0), w * (1 - fx) * (1 - fy))
        np.add.at(acc, (y0, x0 + 1), w * fx * (1 - fy))
        np.add.at(acc, (y0 + 1, x0), w * (1 - fx) * fy)
        np.add.at(acc, (y0 + 1, x0 + 1), w * fx * fy)
    sigma = math.hypot(look.width_px / 2.3548, look.psf_sigma_px)
    out = gaussian_filter(acc, sigma, mode="constant")[1:-1, 1:-1]
    return out * (math.sqrt(2 * math.pi) * sigma)  # a line of unit density peaks at 1


def _halo(
    shape: tuple[int, int], centrelines_px: Sequence[np.ndarray], look: Look, core: np.ndarray
) -> np.ndarray:
    """The phase halo (step 1, ``look.halo``): the filament drawn three times as wide, less the
    filament itself where that is positive: zero on the line, a ring around it."""
    from dataclasses import replace

    wide = filament_signal(shape, centrelines_px, replace(look, width_px=3 * look.width_px))
    wide *= math.hypot(look.width_px / 2.3548, look.psf_sigma_px) / math.hypot(
        3 * look.width_px / 2.3548, look.psf_sigma_px
    )  # the core's brightness spread about thrice as far: a lower, wider profile
    return look.halo * np.clip(wide - core, 0.0, None)


def _debris(
    shape: tuple[int, int],
    signal: np.ndarray,
    look: Look,
    rng: np.random.Generator,
    keep_clear: tuple[int, int, int, int] | None = None,
) -> np.ndarray:
    rows, cols = shape
    yy, xx = np.mgrid[0:rows, 0:cols]
    out = np.zeros(shape, dtype=np.float64)
    placed = 0
    tries = 0
    while placed < look.debris and tries < 200 * max(1, look.debris):
        tries += 1
        cx, cy = rng.uniform(0, cols), rng.uniform(0, rows)
        iy, ix = int(min(rows - 1, cy)), int(min(cols - 1, cx))
        y0, y1, x0, x1 = max(0, iy - 25), min(rows, iy + 26), max(0, ix - 25), min(cols, ix + 26)
        if signal[y0:y1, x0:x1].max() > 0.02:
            continue  # keep debris off the filament, where it would change the truth
        if keep_clear is not None:
            top, left, bottom, right = keep_clear
            if top - 25 < cy < bottom + 25 and left - 25 < cx < right + 25:
                continue  # and off the scale bar, with which it would merge
        sigma = rng.uniform(4, 10)
        out += rng.uniform(0.3, 0.8) * np.exp(-((xx - cx) ** 2 + (yy - cy) ** 2) / (2 * sigma**2))
        # an in-focus speck somewhere else nearby
        sx, sy = int(rng.integers(0, cols)), int(rng.integers(0, rows))
        if signal[max(0, sy - 5) : sy + 6, max(0, sx - 5) : sx + 6].max() < 0.02:
            out[sy : sy + int(rng.integers(1, 3)), sx : sx + int(rng.integers(1, 3))] += 0.9
        placed += 1
    return out


def _illumination(shape: tuple[int, int], amount: float) -> np.ndarray:
    rows, cols = shape
    yy, xx = np.mgrid[0:rows, 0:cols]
    u, v = xx / max(1, cols - 1) - 0.5, yy / max(1, rows - 1) - 0.5
    field = 0.6 * (u + 0.5 * v) - 0.8 * (u * u + v * v) + 0.2
    return 1.0 + amount * field


def _light(shape: tuple[int, int], look: Look) -> np.ndarray:
    """The vignette and the ramp (``look.vignette``, ``look.ramp``): 1 at the centre."""
    rows, cols = shape
    yy, xx = np.mgrid[0:rows, 0:cols]
    u, v = xx / max(1, cols - 1) - 0.5, yy / max(1, rows - 1) - 0.5
    r2 = (u * u + v * v) / 0.5  # 1 in the corners
    return (1.0 - look.vignette * r2) * (1.0 + look.ramp * u)


def bar_box(shape: tuple[int, int], um_per_px: float, look: Look) -> tuple[int, int, int, int] | None:
    """(top, left, bottom, right) px of the scale bar with its text, or None if there is none."""
    rows, cols = shape
    length_px = round(look.scale_bar_um / um_per_px) if um_per_px > 0 else 0
    if look.scale_bar_um <= 0 or length_px < 4 or length_px > cols - 20:
        return None
    thick = max(3, rows // 100)
    size = max(10, rows // 30)
    height = thick + size + 8
    right = cols - 12 if look.bar_corner.endswith("r") else 12 + length_px
    bottom = rows - 12 if look.bar_corner.startswith("b") else 12 + height
    return bottom - height, right - length_px, bottom, right


def _scale_bar(img: np.ndarray, um_per_px: float, look: Look) -> None:
    from PIL import Image, ImageDraw, ImageFont

    box = bar_box(img.shape, um_per_px, look)
    if box is None:
        return
    rows, cols = img.shape
    _, x0, y1, x1 = box
    value = (1.0 if look.bright else 0.0) if look.bar_level is None else look.bar_level
    thick = max(3, rows // 100)
    img[y1 - thick : y1, x0:x1] = value
    if not look.bar_label:
        return
    size = max(10, rows // 30)
    font = ImageFont.load_default(size=size)
    text = f"{look.scale_bar_um:g} um"
    mask = Image.new("L", (cols, rows), 0)
    draw = ImageDraw.Draw(mask)
    w = draw.textlength(text, font=font)
    draw.text(((x0 + x1) / 2 - w / 2, y1 - thick - size - 6), text, fill=255, font=font)
    img[np.asarray(mask) > 127] = value


def free_corner(shape: tuple[int, int], points_px: np.ndarray, um_per_px: float, look: Look) -> str:
    """The scale-bar corner whose box holds the fewest of ``points_px`` (ties: br, bl, tr, tl)."""
    from dataclasses import replace

    best, best_n = "br", None
    for corner in ("br", "bl", "tr", "tl"):
        box = bar_box(shape, um_per_px, replace(look, bar_corner=corner))
        if box is None:
            return "br"
        top, left, bottom, right = box
        pad = 3 * look.width_px
        x, y = points_px[:, 0], points_px[:, 1]
        n = int(((x > left - pad) & (x < right + pad) & (y > top - pad) & (y < bottom + pad)).sum())
        if best_n is None or n < best_n:
            best, best_n = corner, n
    return best


def render(
    shape: tuple[int, int],
    centrelines_px: Sequence[np.ndarray],
    look: Look = Look(),
    um_per_px: float = 0.5,
    seed: int = 0,
) -> np.ndarray:
    """A micrograph (rows, cols) of filaments along ``centrelines_px`` ((n, 2) as (col, row)).

    Returns ``uint8`` or ``uint16`` (``look.bits``). ``um_per_px`` sizes the scale bar only.
    """
    rng = np.random.default_rng(seed)
    signal = filament_signal(shape, centrelines_px, look)
    bar = bar_box(shape, um_per_px, look)
    scene = signal + (_debris(shape, signal, look, rng, bar) if look.debris else 0.0)
    if look.halo:
        scene = scene - _halo(shape, centrelines_px, look, signal)
    lit = scene * look.contrast
    level = look.background + lit if look.bright else look.background + look.contrast - lit
    level = np.clip(level * _illumination(shape, look.illumination), 0.0, 1.0)
    if look.vignette or look.ramp:
        level = level * _light(shape, look)
    if look.bar_before_noise:
        _scale_bar(level, um_per_px, look)
    if look.full_well > 0:
        level = rng.poisson(level * look.full_well) / look.full_well
    level = level + rng.normal(0.0, look.read_noise, shape)
    level = np.clip(level, 0.0, 1.0)
    if not look.bar_before_noise:
        _scale_bar(level, um_per_px, look)
    full = 255 if look.bits == 8 else 65535
    dtype = np.uint8 if look.bits == 8 else np.uint16
    return np.round(level * full).astype(dtype)


# --- analytic centrelines (px) ----------------------------------------------------------------


def arc(center: tuple[float, float], radius: float, start_deg: float, stop_deg: float) -> np.ndarray:
    """A circular arc (n, 2) as (col, row), angles counter-clockwise on screen from +x."""
    n = max(50, int(abs(stop_deg - start_deg) / 360 * 2 * math.pi * radius / 0.5))
    a = np.radians(np.linspace(start_deg, stop_deg, n))
    return np.column_stack((center[0] + radius * np.cos(a), center[1] - radius * np.sin(a)))


def sine(start: tuple[float, float], length: float, amplitude: float, waves: float) -> np.ndarray:
    """A sine wave (n, 2) along +x from ``start``, ``amplitude`` px, ``waves`` periods."""
    x = np.linspace(0.0, length, max(50, int(length / 0.5)))
    return np.column_stack((start[0] + x, start[1] + amplitude * np.sin(2 * math.pi * waves * x / length)))


# --- writers ---------------------------------------------------------------------------------


def write_png(path: str | os.PathLike[str], image: np.ndarray) -> None:
    """An 8- or 16-bit grey PNG, atomically."""
    import imageio.v3 as iio

    atomic_write_with(path, lambda tmp: iio.imwrite(tmp, image, extension=".png"))


def write_jpeg(path: str | os.PathLike[str], image: np.ndarray, quality: int = 75) -> None:
    """An 8-bit grey JPEG at ``quality`` (1-95), atomically (16-bit images are scaled to 8)."""
    from PIL import Image

    a = np.asarray(image)
    if a.dtype != np.uint8:
        a = (a.astype(np.float64) / np.iinfo(a.dtype).max * 255).round().astype(np.uint8)
    atomic_write_with(path, lambda tmp: Image.fromarray(a, "L").save(tmp, format="JPEG", quality=quality))


def jpeg_round_trip(image: np.ndarray, quality: int = 75) -> np.ndarray:
    """``image`` as 8-bit after JPEG compression at ``quality`` and decoding (in memory)."""
    import io

    from PIL import Image

    a = np.asarray(image)
    if a.dtype != np.uint8:
        a = (a.astype(np.float64) / np.iinfo(a.dtype).max * 255).round().astype(np.uint8)
    buf = io.BytesIO()
    Image.fromarray(a, "L").save(buf, format="JPEG", quality=quality)
    buf.seek(0)
    return np.asarray(Image.open(buf).convert("L"))


def write_tiff(
    path: str | os.PathLike[str],
    image: np.ndarray,
    um_per_px: float | None,
    tags: str = "imagej",
    frame_interval_s: float | None = None,
) -> None:
    """A TIFF (one image, or a stack (frames, rows, cols)) with its scale in ``tags``.

    ``tags``: ``"imagej"`` (unit micron, XResolution px per um, and ``finterval``),
    ``"standard"`` (XResolution px per cm, ResolutionUnit 3) or ``"none"``.
    """
    import tifffile

    kwargs: dict = {}
    if um_per_px is not None and tags == "imagej":
        meta: dict = {"unit": "micron"}
        if frame_interval_s:
            meta["finterval"] = frame_interval_s
        if image.ndim == 3:
            meta["axes"] = "TYX"
        kwargs = {"imagej": True, "resolution": (1 / um_per_px, 1 / um_per_px), "metadata": meta}
    elif um_per_px is not None and tags == "standard":
        px_per_cm = 1e4 / um_per_px
        kwargs = {"resolution": (px_per_cm, px_per_cm), "resolutionunit": 3}
    atomic_write_with(path, lambda tmp: tifffile.imwrite(tmp, image, **kwargs))


def write_tiff_stack(
    path: str | os.PathLike[str], frames: np.ndarray, um_per_px: float | None, fps: float
) -> None:
    """A multi-page TIFF stack with ImageJ scale and frame interval."""
    write_tiff(path, np.asarray(frames), um_per_px, "imagej", 1.0 / fps)


def write_mp4(
    path: str | os.PathLike[str], frames: Sequence[np.ndarray], fps: float, name: str | None = None
) -> None:
    """An H.264 MP4 of 8-bit grey frames (even sizes; higher bit depths are scaled to 8),
    atomically; read back and refused (:class:`InputError` naming ``name``, default
    ``path``) unless it holds every frame (:mod:`observe.video_out`)."""
    from .video_out import CheckedMp4

    first = np.asarray(frames[0])
    rows, cols = first.shape

    def write(tmp: str) -> None:
        w = CheckedMp4(
            tmp,
            (cols, rows),
            fps,
            pix_fmt_in="gray",
            quality=9,
            output_params=["-f", "mp4"],
            name=name or os.fspath(path),
        )
        try:
            for f in frames:
                a = np.asarray(f)
                if a.dtype != np.uint8:
                    a = (a.astype(np.float64) / np.iinfo(a.dtype).max * 255).round().astype(np.uint8)
                w.add(np.ascontiguousarray(a))
        except BaseException:
            w.abandon()
            raise
        w.close()

    atomic_write_with(path, write)


def render_video(
    shape: tuple[int, int],
    centrelines_per_frame: Sequence[Sequence[np.ndarray]],
    look: Look = Look(),
    um_per_px: float = 0.5,
    seed: int = 0,
) -> list[np.ndarray]:
    """One :func:`render` per frame (frame ``k`` gets its own noise, seed ``seed + k``)."""
    return [render(shape, lines, look, um_per_px, seed + k) for k, lines in enumerate(centrelines_per_frame)]


def bending_filament(
    n_frames: int, base: tuple[float, float] = (40.0, 100.0)
) -> tuple[list[np.ndarray], np.ndarray]:
    """A filament whose free end travels a known curved path while its middle bends.

    Returns the centreline of every frame ((m, 2) px) and the end's path (n_frames, 2) px:
    frame k (t = k / (n - 1)) ends at ``(150 + 40 t, 100 - 30 sin(pi t))``.
    """
    lines, ends = [], []
    b = np.asarray(base, dtype=np.float64)
    for k in range(n_frames):
        t = k / max(1, n_frames - 1)
        end = np.array([150 + 40 * t, 100 - 30 * math.sin(math.pi * t)])
        mid = (b + end) / 2 + np.array([0.0, 15 * t])
        lines.append(np.vstack([dense(np.array([b, mid]), 0.5), dense(np.array([mid, end]), 0.5)[1:]]))
        ends.append(end)
    return lines, np.asarray(ends)
