"""Native batched TorchRL env over the carry core: B worlds × N humanoids, one ``mujoco.batch`` call.

Optional: importing it needs torch, torchrl and tensordict (``pip install coohoi[baselines]``);
``import coohoi_envs`` never imports it. Keys follow TorchRL's multi-agent convention with the
group name ``"humanoid"`` — the same group ``PettingZooWrapper`` makes of ``coop_carry_v0`` —
so code written against one runs on the other (SPEC §9)::

    ("humanoid", "observation")  (B, N, 298) float32     "state"       (B, N*298) float32
    ("humanoid", "action")       (B, N, 28)  in [-1, 1]
    ("humanoid", "reward")       (B, N, 1)   r_G per agent (averaged if shared_reward)
    ("humanoid", "done" | "terminated" | "truncated")  (B, N, 1) bool
    "done" | "terminated" | "truncated"                (B, 1) bool (one fall ends the world)
    ("humanoid", "info", k)      (B, N) float32 for k in coop_common.INFO_KEYS, amp_obs (B, N, 105)

``termination_reason`` in the info is the code into ``core.REASONS`` (0 none, 1 fall, 2 kick,
3 physics, 4 drop, 5 lean), as the wrapper gives it. Worlds are reset only where ``"_reset"`` says so
(``core.reset(ids)``); ``num_agents=1, object="box"`` is the single-agent task for AMP collection.
On few cores, collect with ``torch.set_num_threads(1)``: torch's threads otherwise compete with
the physics threads (docs/benchmarks.md, "Cooperative env throughput").
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Composite, Unbounded
from torchrl.envs import EnvBase

from ..config import CarryConfig
from .core_face import CoreFace
from .coop_common import AGENT_PREFIX, INFO_KEYS, TERM_KEYS, make_coop_config
from ..terms.stage_metrics import INFO_KEYS as STAGE_KEYS
from ..core import CarryCore, StepResult
from ..humanoid import NUM_DOF
from ..terms.observations import AMP_FEATURE_DIM

GROUP = AGENT_PREFIX  # "humanoid"
_SCALAR_INFO = tuple(k for k in INFO_KEYS if k != "amp_obs")


class CoopCarryTorchEnv(CoreFace, EnvBase):
    """B carry worlds with N humanoids each as one TorchRL env of batch size ``[B]``.

    Config: ``CarryConfig`` fields as kwargs (``COOP_DEFAULTS`` under them for N > 1, the
    single-agent defaults for N = 1, as in ``coop_carry_v0``) or a ready ``config=``.
    """

    def __init__(self, num_worlds: int = 1, num_agents: Optional[int] = None, device: Any = "cpu",
                 config: Optional[CarryConfig] = None, nthread: Optional[int] = None, seed: Optional[int] = None,
                 object: Any = "long_box", **config_kwargs: Any) -> None:
        if config is not None and num_agents is not None and config.num_agents != num_agents:
            raise ValueError(f"num_agents={num_agents} disagrees with config.num_agents={config.num_agents}")
        cfg = make_coop_config(2 if num_agents is None else num_agents, object, config, **config_kwargs)
        super().__init__(device=device, batch_size=torch.Size([num_worlds]))
        self.config = cfg
        self.core = CarryCore(cfg, num_worlds=num_worlds, nthread=nthread, seed=seed)
        self.num_worlds, self.n_agents = num_worlds, cfg.num_agents
        self._make_specs()
        self._obs = np.zeros((num_worlds, self.n_agents, self.core.obs_dim), dtype=np.float32)
        self._info = {k: np.zeros((num_worlds, self.n_agents), np.float32) for k in _SCALAR_INFO}
        self._amp = np.zeros((num_worlds, self.n_agents, AMP_FEATURE_DIM), np.float32)

    # ------------------------------------------------------------------ specs
    def _make_specs(self) -> None:
        B, N, D, dev = self.num_worlds, self.n_agents, self.core.obs_dim, self.device
        amp_dim = AMP_FEATURE_DIM
        info = Composite(
            {k: Unbounded(shape=(B, N), dtype=torch.float32, device=dev) for k in _SCALAR_INFO}
            | {"amp_obs": Unbounded(shape=(B, N, amp_dim), dtype=torch.float32, device=dev)},
            shape=(B, N), device=dev,
        )
        self.observation_spec = Composite(
            {
                GROUP: Composite(
                    observation=Unbounded(shape=(B, N, D), dtype=torch.float32, device=dev),
                    info=info, shape=(B, N), device=dev,
                ),
                "state": Unbounded(shape=(B, N * D), dtype=torch.float32, device=dev),
            },
            shape=(B,), device=dev,
        )
        self.full_action_spec = Composite(
            {GROUP: Composite(action=Bounded(-1.0, 1.0, shape=(B, N, NUM_DOF), dtype=torch.float32, device=dev),
                              shape=(B, N), device=dev)},
            shape=(B,), device=dev,
        )
        self.full_reward_spec = Composite(
            {GROUP: Composite(reward=Unbounded(shape=(B, N, 1), dtype=torch.float32, device=dev),
                              shape=(B, N), device=dev)},
            shape=(B,), device=dev,
        )
        flag = lambda *s: Bounded(0, 1, shape=s, dtype=torch.bool, device=dev)  # noqa: E731
        self.full_done_spec = Composite(
            {
                "done": flag(B, 1), "terminated": flag(B, 1), "truncated": flag(B, 1),
                GROUP: Composite(done=flag(B, N, 1), terminated=flag(B, N, 1), truncated=flag(B, N, 1),
                                 shape=(B, N), device=dev),
            },
            shape=(B,), device=dev,
        )

    # ------------------------------------------------------------------ conversion
    def _t(self, x: np.ndarray) -> torch.Tensor:
        # A copy, never a view: the caches below are overwritten in place by later resets, and a
        # returned tensor sharing their memory would change under the caller (e.g. inside a rollout).
        # numpy copies; torch.tensor(x) would use torch's intra-op threads, which fight the
        # physics threads for the cores (measured: 0.02 ms -> 8 ms per copy on 2 cores).
        t = torch.from_numpy(np.array(x, copy=True))
        return t if self.device.type == "cpu" else t.to(self.device)

    def _store(self, res: StepResult, ids: Optional[np.ndarray] = None) -> None:
        """Cache the outputs of worlds ``ids`` (all), so a partial reset can return every world."""
        sel = slice(None) if ids is None else ids
        self._obs[sel] = res.obs
        for k in TERM_KEYS:
            self._info[k][sel] = res.terms[k]
        N = self.n_agents
        self._info["reward_task"][sel] = res.reward
        self._info["success"][sel] = np.repeat(res.success[:, None], N, axis=1)
        self._info["distance_to_target"][sel] = np.repeat(res.distance[:, None], N, axis=1)
        self._info["termination_reason"][sel] = np.repeat(res.reason[:, None], N, axis=1)
        self._info["handle"][sel] = self.core.handle[sel]
        flags = self.core.stage_flags[sel]  # (n, 6): the world's episode stages so far (SPEC §6)
        for i, k in enumerate(STAGE_KEYS):
            self._info[k][sel] = np.repeat(flags[:, i : i + 1], N, axis=1)
        self._info["start_type"][sel] = np.repeat(self.core.start_type[sel][:, None], N, axis=1)
        self._info["episode_step"][sel] = np.repeat(self.core.steps[sel][:, None], N, axis=1)
        self._info["grip_distance"][sel] = res.grip_distance
        self._amp[sel] = res.amp_obs

    def _observation_td(self) -> TensorDict:
        B, N = self.num_worlds, self.n_agents
        info = {k: self._t(v) for k, v in self._info.items()}
        info["amp_obs"] = self._t(self._amp)
        group = TensorDict({"observation": self._t(self._obs), "info": TensorDict(info, batch_size=(B, N))},
                           batch_size=(B, N), device=self.device)
        return TensorDict({GROUP: group, "state": self._t(self._obs.reshape(B, -1))},
                          batch_size=(B,), device=self.device)

    def _dones(self, td: TensorDict, terminated: np.ndarray, truncated: np.ndarray) -> None:
        N = self.n_agents
        term, trunc = self._t(terminated)[:, None], self._t(truncated)[:, None]
        done = term | trunc
        td.set("done", done), td.set("terminated", term), td.set("truncated", trunc)
        g = td.get(GROUP)
        for k, v in (("done", done), ("terminated", term), ("truncated", trunc)):
            g.set(k, v[:, None].expand(-1, N, 1).clone())

    # ------------------------------------------------------------------ EnvBase hooks
    def _reset(self, tensordict: Optional[TensorDictBase] = None, **kwargs: Any) -> TensorDictBase:
        ids = None
        if tensordict is not None:
            mask = torch.zeros(self.num_worlds, dtype=torch.bool)
            found = False
            for key in ("_reset", (GROUP, "_reset")):
                m = tensordict.get(key, None)
                if m is not None:
                    found = True
                    mask |= m.reshape(self.num_worlds, -1).any(-1).cpu()
            if found and not mask.all():
                ids = np.flatnonzero(mask.numpy())
        self.core.reset(ids)
        self._store(self.core.compute(ids, rewards=ids is None), ids)
        td = self._observation_td()
        none = np.zeros(self.num_worlds, dtype=bool)
        self._dones(td, none, none)
        return td

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = tensordict.get((GROUP, "action"))
        res = self.core.step(action.detach().cpu().numpy())
        self._store(res)
        td = self._observation_td()
        td.set((GROUP, "reward"), self._t(res.reward)[..., None])
        self._dones(td, res.terminated, res.truncated)
        return td

    def _set_seed(self, seed: Optional[int]) -> None:
        self.core.seed(seed)
        if seed is not None:
            torch.manual_seed(seed)  # so rand_step / random policies replay with the env
