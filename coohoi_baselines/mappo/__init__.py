"""MAPPO for cooperative carrying (CooHOI stage 2), initialised from the single-agent AMP skill.

``MappoConfig`` / ``preset`` (config), ``MappoTrainer`` (training loop and checkpoints, in
``trainer``), ``evaluate_mappo`` (evaluation, in ``evaluate``); CLI: ``coohoi train mappo``.
"""

from .config import PRESETS, MappoConfig, preset

__all__ = ["MappoConfig", "PRESETS", "preset"]
