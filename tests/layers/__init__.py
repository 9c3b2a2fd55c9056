"""Whole-project checks: import layers, lazy imports, packaging."""
