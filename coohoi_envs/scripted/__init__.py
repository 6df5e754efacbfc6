"""Scripted control: the PD squeeze plans and controller used by the physics checks and the demo,
synthetic kinematic episodes for the reward-ranking test, and the one-episode-per-world loop with
the hold-the-start-pose reference that the core-level diagnostics share (``episodes``)."""
