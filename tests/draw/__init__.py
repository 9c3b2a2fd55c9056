"""Tests of draw/: the renderer and the palette."""
