"""``coohoi evaluate`` for AMP checkpoints: rebuild the actor, run batched episodes, print the table.

Observation-noise level L means ``obs_noise_std = L · noise_unit`` metres (default unit 0.01 m,
so levels 0–4 are 0–4 cm of Gaussian noise on the task features g; see docs/baselines.md).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Optional, Sequence

from coohoi_envs.config import evaluation_kwargs
from coohoi_envs.humanoid import NUM_DOF

from ..common.checkpoint import load_checkpoint, resolve_checkpoint
from ..common.device import resolve_device
from ..common.envs import env_id_kwargs, make_env
from ..common.evaluation import (MAX_EVAL_WORLDS, markdown_table, method_label, reference_rows, reference_stem,
                                 run_episodes, split_rows, write_tables)
from ..common.networks import PolicyNet, make_actor
from .config import AmpConfig

DEFAULT_NOISE_UNIT = 0.01  # metres of Gaussian std per noise level

def load_policy(ckpt: dict[str, Any], device: Any = "cpu") -> tuple[PolicyNet, Any]:
    """(PolicyNet, ProbabilisticActor) from an AMP checkpoint, in eval mode."""
    cfg = AmpConfig.from_dict(ckpt["config"])
    policy = PolicyNet(int(ckpt["obs_dim"]), int(ckpt.get("act_dim", NUM_DOF)), cfg.net)
    policy.load_state_dict(ckpt["models"]["policy"])
    policy.to(device).eval()
    return policy, make_actor(policy, distribution=cfg.net.distribution)

def evaluate_amp(run_or_checkpoint: str | Path, episodes: int = 1024, seeds: int = 4,
                 obs_noise: Sequence[float] = (0.0,), noise_unit: float = DEFAULT_NOISE_UNIT,
                 env_overrides: Optional[dict] = None, device: str = "auto", method: Optional[str] = None,
                 video: Optional[Path] = None, out_stem: Optional[Path] = None, progress: bool = True,
                 reference: bool = True, stochastic: bool = False) -> list[dict]:
    """Evaluate; write the paper-format table with the stage columns (SPEC §6) to
    ``<run>/eval.{csv,md}`` (or ``out_stem``), and print and write the two reference controllers'
    rows on the same seeds (``eval_reference.{csv,md}``). ``method`` names the row (default: from
    the run's reward weights, so a task-reward-only ablation is not labelled AMP)."""
    path = resolve_checkpoint(run_or_checkpoint)
    device = resolve_device(device)
    ckpt = load_checkpoint(path, map_location=device)
    cfg = AmpConfig.from_dict(ckpt["config"])
    _, actor = load_policy(ckpt, device)
    if method is None:
        method = "CooHOI (AMP, ours)" if cfg.style_reward_weight > 0 else "PPO, task reward only (ours)"
    return evaluate_actor(actor, cfg.env_id, cfg.env_kwargs, Path(out_stem or path.parent / "eval"), episodes, seeds,
                          obs_noise, noise_unit, env_overrides, device, method, video, progress, reference,
                          stochastic)


def evaluate_pretrained(name: str | Path, out_stem: Path, episodes: int = 1024, seeds: int = 4,
                        obs_noise: Sequence[float] = (0.0,), noise_unit: float = DEFAULT_NOISE_UNIT,
                        env_overrides: Optional[dict] = None, device: str = "cpu",
                        video: Optional[Path] = None, progress: bool = True, reference: bool = True,
                        stochastic: bool = False) -> list[dict]:
    """``evaluate_amp`` for a shipped policy (``coohoi_baselines.pretrained``) on its own config."""
    from tensordict.nn import TensorDictModule

    from .. import pretrained

    policy = pretrained.load(name)
    actor = TensorDictModule(policy, in_keys=[("humanoid", "observation")], out_keys=[("humanoid", "action")])
    return evaluate_actor(actor, "CooHOI-Carry-v0", policy.env_kwargs, Path(out_stem), episodes, seeds, obs_noise,
                          noise_unit, env_overrides, device, f"pretrained {policy.name}", video, progress, reference,
                          stochastic)


def evaluate_actor(actor: Any, env_id: str, env_kwargs: dict, stem: Path, episodes: int = 1024, seeds: int = 4,
                   obs_noise: Sequence[float] = (0.0,), noise_unit: float = DEFAULT_NOISE_UNIT,
                   env_overrides: Optional[dict] = None, device: Any = "cpu", method: str = "CooHOI (AMP, ours)",
                   video: Optional[Path] = None, progress: bool = True, reference: bool = True,
                   stochastic: bool = False) -> list[dict]:
    """The evaluation of ``evaluate_amp`` for any TorchRL actor writing ``("humanoid", "action")``
    (``reference=False``: without the reference controllers' rows; ``stochastic``: sampled actions,
    rows marked so — the issue's targets are for deterministic ones)."""
    device = resolve_device(device)
    kwargs = evaluation_kwargs(env_kwargs)  # the task as SPEC's env poses it: no training-only terminations
    kwargs["init"] = "default"  # evaluate from standing starts, not motion-clip states (override: --env-set)
    kwargs.update(env_overrides or {})
    kwargs.pop("obs_noise_std", None)
    rows = []
    for level in obs_noise:
        env = make_env(env_id, min(episodes, MAX_EVAL_WORLDS), 1, device, None,
                       obs_noise_std=float(level) * noise_unit, **kwargs)
        stats = []
        for s in range(seeds):
            stats.append(run_episodes(env, actor, episodes, seed=1000 + s, stochastic=stochastic))
            if progress:
                print(f"  noise {level:g} seed {1000 + s}: SR {100 * stats[-1].success.mean():.2f}%", flush=True)
        conf = env.config
        rows += split_rows(1, method_label(method, stochastic), conf.mass, conf.target_distance, float(level), stats)
    write_tables(rows, stem)
    if reference:
        ref_env = make_env(env_id, min(episodes, MAX_EVAL_WORLDS), 1, device, None, **kwargs)
        ref = reference_rows(ref_env, 1, episodes, seeds, progress)
        write_tables(ref, reference_stem(stem))
        print("Reference controllers (same seeds, nothing learnt):\n" + markdown_table(ref), flush=True)
    if video is not None:
        from ..common.video import record_video

        venv = make_env(env_id, 1, 1, device, None, **kwargs)
        record_video(venv, actor, Path(video), episodes=2)
    return rows


__all__ = ["evaluate_actor", "evaluate_amp", "evaluate_pretrained", "load_policy", "DEFAULT_NOISE_UNIT", "env_id_kwargs"]
