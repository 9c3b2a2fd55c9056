"""Connected regions of a mask (8-connected): each one's bounding box, pixels, area and centroid.

What :mod:`observe.trace` and :mod:`observe.scale_bar` need of a region, from
``scipy.ndimage.label`` and ``find_objects``. ``skimage.measure.regionprops`` gives the same
numbers but imports ``scipy.spatial`` (convex hulls the trace never asks for): about 0.1 CPU s of
every ``trace`` command's start-up.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Region:
    """One connected region of a mask, in the mask's pixels.

    Attributes:
        bbox: (min_row, min_col, max_row, max_col), the max ones past the end (as slices).
        image: the region's own pixels within ``bbox`` (bool, (max_row - min_row, max_col - min_col));
            another region's pixels in the box are False.
        area: the number of pixels.
        centroid: (row, col) mean of the pixels' indices.
    """

    bbox: tuple[int, int, int, int]
    image: np.ndarray
    area: int
    centroid: tuple[float, float]


def regions(mask: np.ndarray) -> Iterator[Region]:
    """The 8-connected regions of the 2-D ``mask``, in the order of their first pixel in a
    row-by-row scan (as ``skimage.measure.regionprops(label(mask, connectivity=2))``)."""
    from scipy.ndimage import find_objects, label

    labels, _ = label(mask, structure=np.ones((3, 3), dtype=bool))
    for k, box in enumerate(find_objects(labels), start=1):
        if box is None:
            continue
        rows, cols = box
        image = labels[box] == k
        r, c = np.nonzero(image)
        yield Region(
            (rows.start, cols.start, rows.stop, cols.stop),
            image,
            len(r),
            (float(r.mean()) + rows.start, float(c.mean()) + cols.start),
        )
