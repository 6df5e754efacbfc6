"""``coohoi train amp``: PPO + AMP on the single-agent carry env.

The shared training flags and their checks live here too (``add_training_arguments``,
``training_overrides``, ``run_training``); MAPPO's CLI reuses them. Mistakes the user made on
the line are ``UsageError``s naming the flag (one line, exit 2: ``coohoi_envs.cli``).
"""

from __future__ import annotations

import argparse
import re
import shlex
import sys
from dataclasses import fields
from pathlib import Path
from typing import Any

from coohoi_envs.cli import UsageError, nonnegative_int, positive_int, user_input

from ..common.periodic_eval import stage_of
from .config import PRESETS, apply_overrides, parse_assignments, preset

# config field → the flag that sets it, so a config error names what the user typed
FIELD_FLAGS = {"num_envs": "--num-envs", "total_frames": "--total-frames", "seed": "--seed", "device": "--device",
               "checkpoint_every": "--checkpoint-every", "collector_workers": "--workers", "env_id": "--env",
               "num_agents": "--num-agents", "object": "--object", "init": "--init",
               "critic_warmup_iters": "--critic-warmup"}


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("amp", help="PPO + adversarial motion prior, single-agent carry skill")
    p.add_argument("--env", default="CooHOI-Carry-v0", help="Gymnasium id (default CooHOI-Carry-v0)")
    add_training_arguments(p, PRESETS, frames="env steps to train for",
                           set_example="lr=3e-4 num_epochs=4 net.actor_hidden=256,128 bf16=True",
                           env_set_example="init=mixed mass=2,5 target_distance=1,3")
    p.set_defaults(func=run)


def add_training_arguments(p: argparse.ArgumentParser, presets: dict, frames: str, set_example: str,
                           env_set_example: str) -> None:
    """The arguments every ``coohoi train`` trainer takes (read back by ``training_overrides``)."""
    p.add_argument("--preset", default="cpu", choices=sorted(presets),
                   help="config preset (default cpu; tiny = a run of seconds to try the pipeline)")
    p.add_argument("--num-envs", type=positive_int, default=None, help="parallel worlds (preset's by default)")
    p.add_argument("--total-frames", type=positive_int, default=None, help=frames)
    p.add_argument("--out", required=True,
                   help="run directory (checkpoint.pt, metrics.csv, curves.png, tb/, config.json)")
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--device", default=None, help="auto | cpu | cuda (default: the preset's, auto = CUDA when present)")
    p.add_argument("--checkpoint-every", type=positive_int, default=None, help="iterations between checkpoints")
    p.add_argument("--workers", type=nonnegative_int, default=None,
                   help="collector worker processes (TorchRL MultiSyncCollector); default: collect in-process")
    p.add_argument("--collector", default=None, choices=("local", "ray"),
                   help="local (default: in-process or --workers processes) | ray: --workers TorchRL RayCollector "
                        "actors (default 2) on a Ray cluster (pip install -e \".[distributed]\")")
    p.add_argument("--ray-address", default=None, metavar="ADDR",
                   help="with --collector ray: 'auto' joins the running cluster, ray://HOST:10001 connects as a "
                        "client; default: start a local cluster")
    p.add_argument("--resume", action="store_true",
                   help="continue from <out>/checkpoint.pt (its config; --set / --env-set change fields of it, "
                        "not its networks' or worlds' shapes)")
    p.add_argument("--init", default=None, metavar="RUN_OR_CHECKPOINT|POLICY|none",
                   help="where the actor and discriminator start: an AMP/MAPPO run or checkpoint, or a shipped "
                        "policy (coohoi_baselines.pretrained name or file: the actor, discriminator untrained); "
                        "'none' = fresh networks")
    p.add_argument("--critic-warmup", type=nonnegative_int, default=None, metavar="ITERS",
                   help="critic-only iterations before the actor trains (preset's by default; for --init)")
    p.add_argument("--set", nargs="*", default=[], metavar="FIELD=VALUE",
                   help=f"config field overrides, e.g. {set_example}")
    p.add_argument("--env-set", nargs="*", default=[], metavar="FIELD=VALUE",
                   help=f"CarryConfig overrides, e.g. {env_set_example}")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def check_env_overrides(env_kwargs: dict, flag: str = "--env-set") -> None:
    """Raise a UsageError naming ``flag`` for an unknown CarryConfig field or a bad value."""
    from coohoi_envs.config import CarryConfig

    with user_input(flag):
        CarryConfig.from_kwargs(**env_kwargs)


def check_config_fields(overrides: dict, config_cls) -> None:
    """Raise a UsageError listing the valid fields for an unknown ``--set`` field (``net.X`` included)."""
    from ..common.networks import NetConfig

    known = {f.name for f in fields(config_cls)}
    net = {f.name for f in fields(NetConfig)}
    for key, value in overrides.items():
        if key == "net" and isinstance(value, dict):
            bad = sorted(set(value) - net)
            if bad:
                raise UsageError(f"--set net.{bad[0]}: unknown network field; valid: "
                                 + ", ".join(f"net.{n}" for n in sorted(net)))
        elif key not in known:
            raise UsageError(f"--set {key}: unknown field; valid: {', '.join(sorted(known - {'env_kwargs'}))}, "
                             "net.<field> (and --env-set for the environment)")


def training_overrides(args: argparse.Namespace, config_cls=None, **named: Any) -> dict[str, Any]:
    """Config overrides from ``--set``, ``--env-set`` and the shared flags, plus ``named`` ones
    (trainer-specific flags); a flag left at None keeps the preset's value. ``config_cls``:
    check the ``--set`` field names against it."""
    overrides, env_kwargs = parsed_sets(args, config_cls)
    check_init(args.init)
    named.update(num_envs=args.num_envs, total_frames=args.total_frames, seed=args.seed, device=args.device,
                 checkpoint_every=args.checkpoint_every, collector_workers=args.workers, collector=args.collector,
                 ray_address=args.ray_address, init=args.init, critic_warmup_iters=args.critic_warmup)
    if args.collector == "ray" and args.workers is None:
        named["collector_workers"] = 2
    overrides.update({k: v for k, v in named.items() if v is not None})
    overrides["env_kwargs"] = env_kwargs
    return overrides


def parsed_sets(args: argparse.Namespace, config_cls=None) -> tuple[dict[str, Any], dict[str, Any]]:
    """(``--set`` fields, checked against ``config_cls`` when given; ``--env-set`` fields, checked
    against CarryConfig), each a dict of Python values."""
    with user_input("--set"):
        overrides = parse_assignments(args.set)
    if config_cls is not None:
        check_config_fields(overrides, config_cls)
    env_kwargs = dict(overrides.pop("env_kwargs", {}))
    with user_input("--env-set"):
        env_kwargs.update(parse_assignments(args.env_set))
    check_env_overrides(env_kwargs)
    return overrides, env_kwargs


def check_init(init: str | None) -> None:
    """Raise a UsageError for an ``--init`` that is neither 'none', a run / checkpoint nor a policy."""
    if init is None or init.lower() == "none":
        return
    from .. import pretrained
    from ..common.checkpoint import resolve_checkpoint

    if pretrained.policy_path(init) is None:
        try:
            resolve_checkpoint(init)
        except FileNotFoundError:
            raise UsageError(f"--init {init}: neither a run / checkpoint nor a policy "
                             f"(shipped: {pretrained.available() or 'none'})") from None


def config_error(err: ValueError, set_fields=()) -> UsageError:
    """A config ValueError as a UsageError naming what the user typed: ``--set lr`` for a field given
    by ``--set`` (``set_fields``), else the flag (``num_envs`` → ``--num-envs``)."""
    msg = str(err)
    given = next((f for f in set_fields if re.match(rf"{re.escape(f)}\b", msg)), None)
    if given is not None:
        return UsageError(f"--set {msg}")
    for name, flag in FIELD_FLAGS.items():
        msg = re.sub(rf"(?<![\w.-]){name}\b", flag, msg)
    return UsageError(msg)


# what a resumed run cannot change: the shapes of its networks, replay and worlds, and where they came from
FROZEN_ON_RESUME = ("net", "amp_obs_steps", "num_envs", "replay_size", "collector", "collector_workers", "init", "seed",
                    "motion_set")
FROZEN_ENV_ON_RESUME = ("num_agents", "object", "dimension_variants", "layout", "handle")


def resume_changes(args: argparse.Namespace, config_cls) -> dict[str, Any]:
    """``--set`` / ``--env-set`` of a resumed run, as overrides of its checkpoint's config: the run
    continues exactly (critic, optimiser, curriculum, worlds, generators) with those fields changed,
    a one-change ablation from a checkpoint (``lr`` reaches Adam too). Shapes cannot change."""
    changes, env_kwargs = parsed_sets(args, config_cls)
    frozen = [f"--set {k}" for k in changes if k in FROZEN_ON_RESUME]
    frozen += [f"--env-set {k}" for k in env_kwargs if k in FROZEN_ENV_ON_RESUME]
    if frozen:
        raise UsageError(f"{', '.join(frozen)}: a resumed run keeps its networks, worlds and objects; "
                         "drop it, or start a new run with --init from this checkpoint")
    if env_kwargs:
        changes["env_kwargs"] = env_kwargs
    return changes


def run(args: argparse.Namespace) -> int:
    from .config import AmpConfig
    from .trainer import AmpTrainer

    return run_training(args, AmpConfig, AmpTrainer, _new_config)


def _new_config(args: argparse.Namespace):
    import gymnasium as gym

    import coohoi_envs  # noqa: F401  (registers the ids)

    try:
        gym.spec(args.env)
    except gym.error.Error as err:
        raise UsageError(f"--env {args.env}: {err} (single-agent ids: {', '.join(coohoi_envs.SINGLE_AGENT_IDS)})") from None
    from .config import AmpConfig

    return preset(args.preset, **training_overrides(args, AmpConfig, env_id=args.env))


def run_training(args: argparse.Namespace, config_cls, trainer_cls, new_config) -> int:
    """Train ``args.out``: from its checkpoint's own config under ``--resume``, else ``new_config(args)``;
    writes ``<out>/curves.png`` at the end."""
    from ..common.checkpoint import CHECKPOINT_NAME, load_checkpoint
    from ..common.device import resolve_device

    out = Path(args.out)
    ckpt_path = out / CHECKPOINT_NAME
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out}: is a file, not a run directory; choose a new --out")
    if ckpt_path.exists() and not args.resume:
        raise UsageError(f"--out {out}: already holds a run ({CHECKPOINT_NAME}); pass --resume to continue it, "
                         "or choose a new --out")
    if args.device is not None:
        with user_input("--device"):
            resolve_device(args.device)
    if args.resume and ckpt_path.exists():
        cfg = config_cls.from_dict(load_checkpoint(ckpt_path)["config"])  # the run's own config
        if args.total_frames is not None:
            cfg.total_frames = args.total_frames
        changes = resume_changes(args, config_cls)
        if changes:
            try:
                cfg = apply_overrides(cfg, **changes)
            except ValueError as err:
                raise config_error(err, parse_assignments(args.set)) from err
        print(f"resuming {ckpt_path}" + (f" with {' '.join(args.set + args.env_set)}" if changes else ""))
    else:
        if args.resume:
            print(f"note: --resume: no {CHECKPOINT_NAME} in {out} yet, starting a new run")
        try:
            cfg = new_config(args)
        except ValueError as err:
            raise config_error(err, parse_assignments(args.set)) from err
    try:
        trainer = trainer_cls(cfg, out, resume=args.resume)
    except ImportError as err:  # --collector ray without the distributed extra
        raise UsageError(f"--collector {getattr(args, 'collector', None)}: {err}; "
                         'install it with pip install -e ".[distributed]"') from err
    except ValueError as err:  # a field value only the trainer can check
        raise config_error(err, parse_assignments(args.set)) from err
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "command.txt", "a") as fh:  # provenance for `coohoi export`'s card; a resume adds a line
        fh.write(getattr(args, "command_line", "coohoi " + shlex.join(sys.argv[1:])) + "\n")
    try:
        trainer.train(progress=not args.no_progress)
    finally:
        trainer.close()
    curves = write_curves(out, f"coohoi train {args.algo}")
    best = trainer.best_eval
    ranked = ", ".join(f"{stage_of(r)} {best[stage_of(r)]:.1f} %" for r in trainer.cfg.eval_rank) if best else ""
    kept = (f"; best {out / 'best.pt'} ({ranked} of {trainer.cfg.eval_episodes} "
            f"{trainer.cfg.eval_start} starts at iteration {best['iteration']})") if best else ""
    print(f"done: {trainer.iteration_count} iterations, {trainer.frames} frames; checkpoint {ckpt_path}; "
          f"curves {curves}{kept}")
    return 0


def write_curves(out: Path, title: str, path: Path | None = None) -> Path:
    """``path`` (default ``<out>/curves.png``): task, held and carry rewards and the success rate
    against frames, from ``<out>/metrics.csv`` (``coohoi train`` at its end, ``coohoi plot``)."""
    from ..reproduce import plot_curves

    return plot_curves({out.name: out}, path or out / "curves.png", title)
