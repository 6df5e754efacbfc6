"""``coohoi evaluate`` for MAPPO checkpoints: the shared actor on N-agent worlds, paper-format rows.

The actor is decentralised (each agent maps its own observation), so a policy trained with two
agents also runs with four (the long box's side handles, ``long_handles``): ``num_agents=(2, 4)``
gives the paper's two- and four-agent rows from one checkpoint. Success, precision, seeds and
observation-noise levels are those of the AMP evaluator (``common.evaluation``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Optional, Sequence

from coohoi_envs.humanoid import NUM_DOF

from ..amp.evaluate import DEFAULT_NOISE_UNIT
from ..common.checkpoint import load_checkpoint, resolve_checkpoint
from ..common.device import resolve_device
from ..common.evaluation import (MAX_EVAL_WORLDS, markdown_table, method_label, reference_rows, reference_stem,
                                 run_episodes, split_rows, write_tables)
from ..common.networks import PolicyNet
from .config import MappoConfig
from .trainer import make_coop_env
from .networks import make_shared_actor


def method_name(cfg: MappoConfig) -> str:
    """The table's "Method": "CooHOI (MAPPO, ours)" or "From Scratch", plus the ablations."""
    name = "From Scratch" if cfg.from_scratch else "CooHOI (MAPPO, ours)"
    abl = [s for s, on in (("no stand point", cfg.no_stand_point), ("no dynamics obs", cfg.no_dynamics_obs),
                           ("no reverse walk", cfg.no_reverse_walk)) if on]
    return name + (f" [{', '.join(abl)}]" if abl else "")


def load_shared_actor(ckpt: dict[str, Any], layout: Any, device: Any = "cpu"):
    """(PolicyNet, ProbabilisticActor over the group) from a MAPPO checkpoint, eval mode."""
    cfg = MappoConfig.from_dict(ckpt["config"])
    obs_dim = int(ckpt["obs_dim"])
    policy = PolicyNet(obs_dim, int(ckpt.get("act_dim", NUM_DOF)), cfg.net)
    policy.load_state_dict(ckpt["models"]["policy"])
    policy.to(device).eval()
    return policy, make_shared_actor(policy, cfg.net.distribution)


def evaluate_mappo(run_or_checkpoint: str | Path, episodes: int = 1024, seeds: int = 4,
                   obs_noise: Sequence[float] = (0.0,), noise_unit: float = DEFAULT_NOISE_UNIT,
                   env_overrides: Optional[dict] = None, device: str = "auto", method: Optional[str] = None,
                   video: Optional[Path] = None, out_stem: Optional[Path] = None, progress: bool = True,
                   num_agents: Optional[Sequence[int]] = None, reference: bool = True,
                   stochastic: bool = False) -> list[dict]:
    """Evaluate for each agent count and noise level; print progress, write ``<run>/eval.{csv,md}``
    (paper columns and SPEC §6 stage columns), and print and write the two reference controllers'
    rows per agent count on the same seeds (``eval_reference.{csv,md}``; ``reference=False`` skips them)."""
    path = resolve_checkpoint(run_or_checkpoint)
    device = resolve_device(device)
    ckpt = load_checkpoint(path, map_location=device)
    cfg = MappoConfig.from_dict(ckpt["config"])
    method = method or method_name(cfg)
    kwargs = dict(cfg.env_kwargs)
    kwargs["init"] = "default"  # standing starts, whatever the run trained with (override: --env-set)
    kwargs.update(env_overrides or {})
    kwargs.pop("obs_noise_std", None)
    counts = list(num_agents) if num_agents else [int(ckpt.get("num_agents", cfg.num_agents))]
    rows, ref, actor, env = [], [], None, None
    for n in counts:
        for level in obs_noise:
            env = make_coop_env(cfg, min(episodes, MAX_EVAL_WORLDS), None, num_agents=n,
                                obs_noise_std=float(level) * noise_unit, **kwargs)
            if actor is None:
                _, actor = load_shared_actor(ckpt, env.obs_layout, device)
            stats = []
            for s in range(seeds):
                stats.append(run_episodes(env, actor, episodes, seed=1000 + s, stochastic=stochastic))
                if progress:
                    print(f"  {n} agents, noise {level:g}, seed {1000 + s}: SR {100 * stats[-1].success.mean():.2f}%",
                          flush=True)
            conf = env.config
            rows += split_rows(n, method_label(method, stochastic), conf.mass, conf.target_distance, float(level),
                               stats)
        if reference:
            ref += reference_rows(make_coop_env(cfg, min(episodes, MAX_EVAL_WORLDS), None, num_agents=n, **kwargs),
                                  n, episodes, seeds, progress)
    stem = Path(out_stem or path.parent / "eval")
    write_tables(rows, stem)
    if reference:
        write_tables(ref, reference_stem(stem))
        print("Reference controllers (same seeds, nothing learnt):\n" + markdown_table(ref), flush=True)
    if video is not None:
        from ..common.video import record_video

        venv = make_coop_env(cfg, 1, None, num_agents=counts[0], **kwargs)
        record_video(venv, actor, Path(video), episodes=2)  # world 0: every agent, the object and the target
    return rows


__all__ = ["evaluate_mappo", "load_shared_actor", "method_name"]
