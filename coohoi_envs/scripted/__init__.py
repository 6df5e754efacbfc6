"""Scripted control: the PD squeeze plans and controller used by the physics checks and the demo,
and synthetic kinematic episodes for the reward-ranking test."""
