"""The Pygame front end: the interactive sandbox app (drawing lives in ``draw``).

Nothing here is imported by ``sim_core`` or ``headless``; data flows from the
engine to the front end only.
"""
