"""Tests of observe/: micrographs and videos (read, trace, track, compare, synth)."""
