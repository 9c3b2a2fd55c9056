"""Micrographs and videos of robots: reading them, tracing, tracking, comparing.

Imports only :mod:`sim_core` (plus NumPy); scikit-image, imageio,
imageio-ffmpeg and tifffile are loaded inside the functions that need them.

The one pixel <-> um mapping is :class:`observe.pixels.PixelMap`: pixel
``(col, row)`` (row 0 at the image's top) has its centre at
``x_um = origin_x + col * s`` and ``y_um = origin_y + (height - 1 - row) * s``
with ``s`` the micrometres per pixel. The origin is the centre of the
bottom-left pixel, so image and scene both grow right and up from there.
"""
