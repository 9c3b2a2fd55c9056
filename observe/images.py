"""Reading still images (PNG, JPEG, 8- or 16-bit TIFF, grey or colour) as grey arrays.

Every image becomes a 2-D ``float32`` array of grey values scaled to
0..1 (the full range of its integer type: 255 or 65535), so thresholds mean
the same for 8- and 16-bit files. Colour is turned to grey with the
ITU-R BT.709 luma weights (an alpha channel is dropped). Every problem (no
file, empty, truncated, not an image, several pages where one is needed) is
one :class:`~sim_core.errors.InputError` naming the file.

Bounded before decoding: a path that is not a regular file (a FIFO, a
device) is refused before it is opened, a file over the input cap
(``--max-input-mb``) before it is read, and an image whose header declares
more than :data:`MAX_FRAME_PX` pixels before its pixels are decoded (a small
compressed file can declare billions).
"""

from __future__ import annotations

import contextlib
import logging
import os
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sim_core import InputError
from sim_core.files import MAX_INPUT_MB, check_user_file

from .tiff_scale import TiffScale, scale_from_tags

STILL_SUFFIXES = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp")
TIFF_SUFFIXES = (".tif", ".tiff")
MIN_SIZE_PX = 8
"""An image smaller than this on either side holds no filament to trace."""
MAX_FRAME_PX = 2**26
"""Most pixels in one image or video frame (67,108,864, e.g. 8192 x 8192): its grey copy is
256 MB of float32; a 16-bit colour frame of this size holds about 1.5 GB while it is read
(400 MB decoded, 800 MB as float32 colour, the grey copy)."""

LUMA = np.array([0.2126, 0.7152, 0.0722], dtype=np.float32)


@dataclass(frozen=True)
class Still:
    """One image as grey values 0..1 and what its file says about scale.

    Attributes:
        grey: (rows, cols) float32, 0 = black, 1 = the type's full scale.
        path: the file it came from.
        bit_depth: bits per sample in the file (8 or 16; 32 for float TIFFs).
        um_per_px: scale from the file's tags (TIFF only), or None.
        scale_source: where ``um_per_px`` came from, for messages.
    """

    grey: np.ndarray
    path: str
    bit_depth: int
    um_per_px: float | None = None
    scale_source: str = "none"


def check_file(path: str | os.PathLike[str], kind: str, max_mb: float = MAX_INPUT_MB) -> str:
    """Raise :class:`InputError` unless ``path`` is a non-empty regular file of at most
    ``max_mb`` MB (never opened here, so a FIFO cannot block); return its name."""
    where = str(path)
    size = check_user_file(path, kind, "", max_mb)
    if size == 0:
        raise InputError(where, "", f"empty file (0 bytes); expected {kind}")
    return where


def check_frame_size(where: str, cols: int, rows: int, field: str = "") -> None:
    """Raise :class:`InputError` if a ``cols`` x ``rows`` frame is over :data:`MAX_FRAME_PX`."""
    if cols * rows > MAX_FRAME_PX:
        raise InputError(
            where,
            field,
            f"the image declares {cols} x {rows} px ({cols * rows:,} pixels); expected at most "
            f"{MAX_FRAME_PX:,} pixels per frame (8192 x 8192)",
        )


def check_tiff_page(where: str, page: Any, field: str = "") -> None:
    """The pixel budget for one TIFF page, from its tags (nothing decoded)."""
    key = getattr(page, "keyframe", None) or page
    depth = max(1, int(getattr(key, "imagedepth", 1) or 1))
    check_frame_size(where, int(key.imagewidth), int(key.imagelength) * depth, field)


@contextlib.contextmanager
def quiet_tifffile() -> Iterator[None]:
    """Mute tifffile's log lines ("incorrect StripByteCounts count") while a TIFF is read.

    What they say about a damaged file reaches the user as the one-line
    :class:`InputError` of the read that fails, or not at all when the data read
    is whole; a log line on stderr beside it would only be noise.
    """
    logger = logging.getLogger("tifffile")
    level = logger.level
    logger.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        logger.setLevel(level)


def to_grey(raw: np.ndarray, where: str) -> tuple[np.ndarray, int]:
    """A decoded image array (rows, cols[, channels]) as grey 0..1 float32 and its bit depth."""
    a = np.asarray(raw)
    if a.ndim == 3 and a.shape[2] in (3, 4):
        rgb = a[..., :3]
    elif a.ndim == 3 and a.shape[2] in (1, 2):
        rgb = None
        a = a[..., 0]
    elif a.ndim == 2:
        rgb = None
    else:
        raise InputError(where, "", f"expected a 2-D grey or colour image, got an array of shape {a.shape}")
    src = rgb if rgb is not None else a
    if src.dtype == np.uint8:
        depth, full = 8, 255.0
    elif src.dtype == np.uint16:
        depth, full = 16, 65535.0
    elif src.dtype == np.bool_:
        depth, full = 1, 1.0
    elif np.issubdtype(src.dtype, np.floating):
        depth, full = 32, 1.0
    elif np.issubdtype(src.dtype, np.integer):
        depth, full = src.dtype.itemsize * 8, float(np.iinfo(src.dtype).max)
    else:
        raise InputError(where, "", f"expected integer or float pixels, got {src.dtype}")
    f = src.astype(np.float32) / np.float32(full)
    grey = f @ LUMA if rgb is not None else f
    # only floats can hold NaN or infinities: an integer image skips a whole-image pass
    if np.issubdtype(src.dtype, np.floating) and not np.isfinite(grey).all():
        raise InputError(where, "", "the image holds NaN or infinite pixel values")
    if min(grey.shape) < MIN_SIZE_PX:
        raise InputError(
            where,
            "",
            f"expected an image at least {MIN_SIZE_PX} x {MIN_SIZE_PX} px, "
            f"got {grey.shape[1]} x {grey.shape[0]}",
        )
    return np.ascontiguousarray(grey, dtype=np.float32), depth


def read_still(path: str | os.PathLike[str], page: int = 0, max_mb: float = MAX_INPUT_MB) -> Still:
    """Read one image (page ``page`` of a TIFF); raise :class:`InputError` on any problem."""
    where = check_file(path, "an image (PNG, JPEG or TIFF)", max_mb)
    if Path(where).suffix.lower() in TIFF_SUFFIXES:
        return _read_tiff_page(where, page)
    _check_pillow_header(where)
    import imageio.v3 as iio

    try:
        raw = iio.imread(where, plugin="pillow")  # not every plugin in turn (a bad file would reach DICOM)
    except Exception as err:  # decoders raise many types (OSError, ValueError, SyntaxError...)
        raise InputError(
            where, "", f"cannot decode the image (truncated or not an image?): {_short(err)}"
        ) from None
    if raw.ndim == 4 or (raw.ndim == 3 and raw.shape[-1] not in (1, 2, 3, 4)):
        raise InputError(where, "", "expected one image, found an animation; use it as a video")
    grey, depth = to_grey(raw, where)
    return Still(grey, where, depth)


def _read_tiff_page(where: str, page: int) -> Still:
    import tifffile

    try:
        with quiet_tifffile(), tifffile.TiffFile(where) as tif:
            pages = tif.pages
            if len(pages) == 0:
                raise InputError(where, "", "the TIFF file holds no image")
            if page >= len(pages):
                raise InputError(where, "--frame", f"expected a frame 0..{len(pages) - 1}, got {page}")
            p = pages[page]
            check_tiff_page(where, p)
            raw = p.asarray()
            scale = scale_from_tags(pages[0], tif.imagej_metadata, where)
    except InputError:
        raise
    except Exception as err:
        raise InputError(
            where, "", f"cannot decode the TIFF (truncated or not a TIFF?): {_short(err)}"
        ) from None
    grey, depth = to_grey(raw, where)
    return Still(grey, where, depth, scale.um_per_px, scale.source)


def _check_pillow_header(where: str) -> None:
    """The pixel budget from a PNG/JPEG/BMP header, before its pixels are decoded.

    Pillow's own bomb check (a warning above 89 million pixels, an error above
    twice that) is off while the header is read: ours is lower, and one line
    that says what the file declares.
    """
    from PIL import Image

    limit = Image.MAX_IMAGE_PIXELS
    try:
        Image.MAX_IMAGE_PIXELS = None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(where) as im:
                cols, rows = im.size
                animated = bool(getattr(im, "is_animated", False))
    except Exception:  # not an image Pillow can open: the decoder below says so
        return
    finally:
        Image.MAX_IMAGE_PIXELS = limit
    check_frame_size(where, cols, rows)
    if animated:  # refused before its frames are decoded, all of which the reader would hold
        raise InputError(where, "", "expected one image, found an animation; use it as a video")


def tiff_info(where: str) -> tuple[int, TiffScale]:
    """Number of pages of a TIFF and its scale tags (:class:`InputError` if unreadable)."""
    import tifffile

    try:
        with quiet_tifffile(), tifffile.TiffFile(where) as tif:
            n = len(tif.pages)
            if n == 0:
                raise InputError(where, "", "the TIFF file holds no image")
            scale = scale_from_tags(tif.pages[0], tif.imagej_metadata, where)
    except InputError:
        raise
    except Exception as err:
        raise InputError(
            where, "", f"cannot decode the TIFF (truncated or not a TIFF?): {_short(err)}"
        ) from None
    return n, scale


def _short(err: BaseException) -> str:
    text = " ".join(str(err).split()) or type(err).__name__
    return text[:160]
