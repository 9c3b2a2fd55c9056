"""Drawing: the renderer and the view transform (pygame only).

Used by the sandbox (on screen) and by the headless exports (PNG files), so a
screenshot and a replay image of the same state look alike. Depends on
``sim_core`` and pygame, nothing else of this project.
"""
