"""MAPPO's networks: the shared actor (``common.networks.PolicyNet``, unchanged) and the centralised critic.

CTDE: the actor of agent i reads only ``("humanoid", "observation")[..., i, :]`` (one
``PolicyNet`` applied to every agent's row: parameter sharing, decentralised execution); the
critic reads the global ``"state"`` (all agents' observations, ``possible_agents`` order) and,
with ``critic_input="obs+state"``, the agent's own observation too, V_i = V(o_i, s) — the
paper's Eq. (4) without the other agents' actions. One critic parameter set serves all agents
(the paper shares both networks), so each agent gets its own value for its own reward r_G,i
(its own r_walk, r_held): per-agent GAE.
"""

from __future__ import annotations

from typing import Any, Optional

import torch
from torch import nn
from torchrl.modules import ProbabilisticActor, ValueOperator

from ..common.collect import GROUP
from ..common.networks import NetConfig, PolicyNet, ValueNet, make_actor
from ..common.normalization import RunningNorm, RunningValueNorm

OBS_KEY = (GROUP, "observation")
STATE_KEY = "state"
VALUE_KEY = (GROUP, "state_value")


class CentralValue(nn.Module):
    """(obs (..., N, D), state (..., N·D)) → per-agent values (..., N, 1) in reward units."""

    def __init__(self, obs_dim: int, num_agents: int, cfg: NetConfig, critic_input: str = "obs+state",
                 value_norm: Optional[RunningValueNorm] = None) -> None:
        super().__init__()
        self.obs_dim, self.num_agents, self.critic_input = int(obs_dim), int(num_agents), critic_input
        in_dim = (obs_dim if critic_input == "obs+state" else 0) + num_agents * obs_dim
        self.in_dim = in_dim
        self.value = ValueNet(in_dim, cfg, RunningNorm(in_dim, clip=cfg.obs_clip), value_norm)

    def critic_input_tensor(self, obs: torch.Tensor, state: torch.Tensor) -> torch.Tensor:
        """The critic's input rows (..., N, in_dim), before normalisation."""
        s = state.unsqueeze(-2).expand(*state.shape[:-1], self.num_agents, state.shape[-1])
        return torch.cat((obs, s), dim=-1) if self.critic_input == "obs+state" else s

    def forward(self, obs: torch.Tensor, state: torch.Tensor) -> torch.Tensor:
        return self.value(self.critic_input_tensor(obs, state))

    @property
    def in_norm(self) -> RunningNorm:
        return self.value.in_norm

    @property
    def value_norm(self) -> Optional[RunningValueNorm]:
        return self.value.value_norm

    @torch.no_grad()
    def update_input_norm(self, obs: torch.Tensor, state: torch.Tensor) -> None:
        self.in_norm.update(self.critic_input_tensor(obs, state))


def make_shared_actor(policy: PolicyNet, distribution: str = "normal") -> ProbabilisticActor:
    """The TorchRL actor over the group: ``policy`` maps the last dim, so every agent uses the same weights."""
    return make_actor(policy, obs_key=OBS_KEY,
                      action_key=(GROUP, "action"), distribution=distribution)


def make_central_critic(value: CentralValue) -> ValueOperator:
    return ValueOperator(value, in_keys=[OBS_KEY, STATE_KEY], out_keys=[VALUE_KEY])


def build_policy(obs_dim: int, act_dim: int, cfg: NetConfig, device: Any = "cpu") -> PolicyNet:
    """A fresh ``PolicyNet`` with its own observation normaliser (the AMP actor's architecture)."""
    return PolicyNet(obs_dim, act_dim, cfg, RunningNorm(obs_dim, clip=cfg.obs_clip)).to(device)


__all__ = ["CentralValue", "make_shared_actor", "make_central_critic", "build_policy", "OBS_KEY", "STATE_KEY",
           "VALUE_KEY"]
