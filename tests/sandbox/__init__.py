"""Tests of sandbox/: the live app under the SDL dummy driver."""
