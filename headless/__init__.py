"""Headless commands: replay, exports, figures, imports and batch runs (no window)."""
