"""Studies a command drives: the sweep's chunks and merge, the comparison with the rod reference."""
