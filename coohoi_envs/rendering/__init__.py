"""Offscreen rendering: cameras and frames, and the ``coohoi render`` commands."""
