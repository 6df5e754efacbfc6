"""PPO + adversarial motion prior (AMP) for the single-agent carry skill (CooHOI stage 1).

``AmpConfig`` / ``preset`` (config), ``AmpTrainer`` (training loop and checkpoints),
``evaluate_amp`` / ``load_policy`` (evaluation); CLI: ``coohoi train amp``.
"""

from .config import PRESETS, AmpConfig, preset

__all__ = ["AmpConfig", "PRESETS", "preset"]
