"""The Pygame front end: view, renderer (shared with headless replay), sandbox app.

Nothing here is imported by ``sim_core``; data flows from the engine to the
front end only.
"""
