"""Tests of headless/: the commands as a user runs them and the files they write."""
