"""SPEC §9's public name for the reward functions: ``coohoi_envs.rewards`` is ``coohoi_envs.terms.rewards``."""

from .terms.rewards import *  # noqa: F401,F403
