"""Batched rollout collection over a TorchRL env, with AMP feature stacking across steps.

One process, one env of batch size ``[B]`` (``CoopCarryTorchEnv``: ``mujoco.batch`` steps all
worlds at once), one batched policy call per step. Works for any number of agents N in the
``"humanoid"`` group, so the AMP (N = 1) and MAPPO (N ≥ 2) trainers share it.

AMP stacking: each agent keeps the last K frames of its AMP features (``amp_obs``, 105 per
frame). A transition s_t → s_{t+1} is scored on ``[a_{t-K+2}, ..., a_t, a_{t+1}]`` (oldest
first, the layout of ``MotionLibrary.sample_amp_obs``). At a done step ``a_{t+1}`` is the
*final* frame of the ending episode (the env's ``("next", ...)`` entry, before the reset); the
history then restarts from the new episode's first frame, repeated K times, so no stack ever
mixes two episodes.
"""

from __future__ import annotations

import time
from typing import Any, Optional

import torch
from tensordict import LazyStackedTensorDict, TensorDictBase
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType, set_exploration_type

from .env_state import get_env_state, set_env_state

GROUP = "humanoid"
AMP_KEY = (GROUP, "info", "amp_obs")
AMP_STACK_KEY = (GROUP, "amp_stack")  # (B, T, N, K*105) features of each transition


class NonFiniteError(RuntimeError):
    """Raised when a batch, loss or gradient holds NaN/inf, before anything is updated."""


def check_finite(name: str, x: torch.Tensor) -> None:
    """Raise ``NonFiniteError`` naming ``name`` and the first bad index if ``x`` is not all finite."""
    bad = ~torch.isfinite(x)
    if bad.any():
        idx = tuple(int(i) for i in bad.nonzero()[0])
        raise NonFiniteError(f"{name} holds {int(bad.sum())} non-finite value(s) (first at index {idx}: "
                             f"{x[idx].item()}); refusing to update the networks with it")


def stack_steps(steps: list[TensorDictBase]) -> TensorDictBase:
    """The (B, T) tensordict of T (B,) steps: ``torch.stack(steps, 1)``'s result, built as a lazy
    stack made contiguous, in about half its time (10 vs 19 ms for 32 steps of 64 worlds on a loaded
    core: collection's overhead beside the env, issue 15)."""
    return LazyStackedTensorDict.lazy_stack(steps, dim=1).contiguous()


class AmpHistory:
    """Per-world, per-agent ring of the last K AMP frames."""

    def __init__(self, num_steps: int) -> None:
        if num_steps < 2:
            raise ValueError(f"amp_obs_steps must be >= 2 (a transition), got {num_steps}")
        self.K = num_steps
        self.frames: Optional[torch.Tensor] = None  # (B, N, K, F)
        self.pending: Optional[torch.Tensor] = None  # (B,) worlds whose restart awaits the next batch

    def reset(self, amp: torch.Tensor, mask: Optional[torch.Tensor] = None) -> None:
        """Restart the history of worlds ``mask`` (all) from frame ``amp`` (B, N, F)."""
        fresh = amp.unsqueeze(-2).expand(*amp.shape[:-1], self.K, amp.shape[-1])
        if self.frames is None or mask is None:
            self.frames = fresh.clone()
        else:
            m = mask.reshape(-1, *([1] * (fresh.ndim - 1)))
            self.frames = torch.where(m, fresh, self.frames)

    def push(self, amp_next: torch.Tensor) -> torch.Tensor:
        """Append frame ``a_{t+1}``; returns the transition's stack (B, N, K*F), oldest first."""
        self.frames = torch.cat((self.frames[..., 1:, :], amp_next.unsqueeze(-2)), dim=-2)
        return self.frames.flatten(-2)

    def stack_trajectory(self, td: TensorDictBase, next_root_amp: Optional[torch.Tensor] = None) -> torch.Tensor:
        """The (B, T, N, K*F) stacks of a (B, T) batch of transitions, continuing this history.

        After a done step the history restarts from the next step's root frame (the new
        episode's first). For the batch's last step that frame is ``next_root_amp`` when the
        caller has it (in-process collection); otherwise the restart waits for the next batch's
        first root frame (worker-process collection), which is the same frame.
        """
        amp_root, amp_next = td.get(AMP_KEY), td.get(("next",) + AMP_KEY)
        done = td.get(("next", "done")).reshape(td.shape[0], td.shape[1])
        if self.frames is None:
            self.reset(amp_root[:, 0])
        elif self.pending is not None:
            self.reset(amp_root[:, 0], self.pending)
        self.pending = None
        T = td.shape[1]
        stacks = []
        for t in range(T):
            stacks.append(self.push(amp_next[:, t]))
            if not done[:, t].any():
                continue
            if t + 1 < T:
                self.reset(amp_root[:, t + 1], done[:, t])
            elif next_root_amp is not None:
                self.reset(next_root_amp, done[:, t])
            else:
                self.pending = done[:, t].clone()
        return torch.stack(stacks, dim=1)


class RolloutCollector:
    """Steps ``env`` with ``policy`` for T steps at a time; keeps the env's current tensordict."""

    def __init__(self, env: EnvBase, policy: Any, amp_steps: int = 2, device: Any = "cpu") -> None:
        self.env, self.policy, self.device = env, policy, torch.device(device)
        self.history = AmpHistory(amp_steps)
        self.td: Optional[TensorDictBase] = None
        self.env_seconds = 0.0  # time inside the env's step (+ autoreset) during the last collect()

    def reset(self) -> None:
        self.td = self.env.reset()
        self.history.reset(self.td.get(AMP_KEY))

    @torch.no_grad()
    def collect(self, horizon: int, exploration: ExplorationType = ExplorationType.RANDOM) -> TensorDictBase:
        """A (B, T) tensordict of transitions with ``("next", ...)`` and ``AMP_STACK_KEY``."""
        if self.td is None:
            self.reset()
        steps = []
        self.env_seconds = 0.0
        with set_exploration_type(exploration):
            for _ in range(horizon):
                td = self.policy(self.td)
                t0 = time.perf_counter()
                td, self.td = self.env.step_and_maybe_reset(td)
                self.env_seconds += time.perf_counter() - t0
                steps.append(td)
        out = stack_steps(steps)
        out.set(AMP_STACK_KEY, self.history.stack_trajectory(out, self.td.get(AMP_KEY)))
        return out

    def env_state(self) -> Any:
        """The physics of every world (``common.env_state``), for bit-exact resume."""
        return get_env_state(self.env)

    def load_env_state(self, state: Any) -> None:
        set_env_state(self.env, state)

    def close(self) -> None:
        pass

    # -------------------------------------------------------------- resume support
    def state_dict(self) -> dict[str, Any]:
        """The current observation tensordict (as (key, tensor) pairs) and the AMP history."""
        leaves = None if self.td is None else [
            (k if isinstance(k, tuple) else (k,), v) for k, v in self.td.items(True, True)]
        return {"td": leaves, "history": self.history.frames}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if state["td"] is None:
            self.td = None
            return
        td = self.env.full_observation_spec.zero().update(self.env.full_done_spec.zero())
        for key, value in state["td"]:
            td.set(tuple(key), value.to(self.env.device))
        self.td = td
        self.history.frames = state["history"]
