"""Native batched TorchRL env (issue 4, SPEC §9): specs, partial resets, seeding, equivalence."""

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")
from tensordict import TensorDict  # noqa: E402
from torchrl.envs.utils import check_env_specs  # noqa: E402

import coohoi_envs  # noqa: E402,F401
from coohoi_envs import coop_carry_v0  # noqa: E402
from coohoi_envs.config import CarryConfig  # noqa: E402
from coohoi_envs.faces.coop_common import INFO_KEYS  # noqa: E402
from coohoi_envs.faces.torchrl_env import CoopCarryTorchEnv  # noqa: E402


@pytest.mark.parametrize("n,obj", [(1, "box"), (2, "long_box"), (3, "long_box"), (4, "long_box")])
def test_check_env_specs_and_shapes(n, obj):
    B = 3
    env = CoopCarryTorchEnv(num_worlds=B, num_agents=n, object=obj, seed=0)
    check_env_specs(env)
    td = env.rollout(4)
    assert td.batch_size == (B, 4)
    assert td["humanoid", "observation"].shape == (B, 4, n, 298)
    assert td["humanoid", "action"].shape == (B, 4, n, 28)
    nxt = td["next"]
    assert nxt["humanoid", "reward"].shape == (B, 4, n, 1)
    for k in ("done", "terminated", "truncated"):
        assert nxt[k].shape == (B, 4, 1) and nxt["humanoid", k].shape == (B, 4, n, 1)
    assert nxt["state"].shape == (B, 4, n * 298)
    assert torch.equal(nxt["state"], nxt["humanoid", "observation"].reshape(B, 4, -1))
    assert set(nxt["humanoid", "info"].keys()) == set(INFO_KEYS)
    assert nxt["humanoid", "info", "amp_obs"].shape == (B, 4, n, 105)
    assert nxt["humanoid", "info", "success"].shape == (B, 4, n)


def test_matches_parallel_env_and_gym_env():
    """The same core: native env (B=1) == coop_carry_v0 == CooHOI-Carry-v0 for the same seed and actions."""
    rng = np.random.default_rng(1)
    env = CoopCarryTorchEnv(num_worlds=1, num_agents=2, seed=4)
    par = coop_carry_v0.parallel_env(num_agents=2, seed=4)
    td = env.reset()
    p_obs, _ = par.reset()
    for _ in range(10):
        assert np.array_equal(td["humanoid", "observation"][0].numpy(), np.stack([p_obs[a] for a in par.possible_agents]))
        act = rng.uniform(-1, 1, (2, 28)).astype(np.float32)
        td["humanoid", "action"] = torch.from_numpy(act)[None]
        td = env.step(td)["next"]
        p_obs, p_rew, *_ = par.step({a: act[i] for i, a in enumerate(par.possible_agents)})
        assert td["humanoid", "reward"][0, :, 0].tolist() == [p_rew[a] for a in par.possible_agents]

    single = CoopCarryTorchEnv(num_worlds=1, num_agents=1, object="box")
    genv = gym.make("CooHOI-Carry-v0").unwrapped
    single.set_seed(9)
    td = single.reset()
    g_obs, _ = genv.reset(seed=9)
    for _ in range(5):
        assert np.array_equal(td["humanoid", "observation"][0, 0].numpy(), g_obs)
        act = rng.uniform(-1, 1, 28).astype(np.float32)
        td["humanoid", "action"] = torch.from_numpy(act)[None, None]
        td = single.step(td)["next"]
        g_obs, g_r, *_ = genv.step(act)
        assert td["humanoid", "reward"].item() == pytest.approx(g_r, abs=0)


def test_partial_reset_touches_only_masked_worlds():
    env = CoopCarryTorchEnv(num_worlds=3, num_agents=2, seed=0)
    env.rollout(3, break_when_any_done=False)
    before = env.core._qpos.copy()
    steps = env.core.steps.copy()
    out = env.reset(TensorDict({"_reset": torch.tensor([[True], [False], [True]])}, batch_size=[3]))
    assert env.core.steps.tolist() == [0, int(steps[1]), 0]
    assert np.array_equal(env.core._qpos[1], before[1])
    assert not np.array_equal(env.core._qpos[0], before[0])
    assert not out["done"].any()
    # a group-level mask works too
    out = env.reset(TensorDict({"humanoid": TensorDict({"_reset": torch.tensor([[[False], [False]], [[True], [False]],
                                                                                 [[False], [False]]])},
                                                        batch_size=[3, 2])}, batch_size=[3]))
    assert env.core.steps[1] == 0 and env.core.steps[0] == 0


def test_autoreset_rollout_and_termination_codes():
    env = CoopCarryTorchEnv(num_worlds=4, num_agents=2, max_episode_steps=20)
    env.set_seed(0)
    td = env.rollout(45, break_when_any_done=False)
    nxt = td["next"]
    assert nxt["done"].sum() >= 4  # every world ended at least once (fall or the 20-step limit)
    reason = nxt["humanoid", "info", "termination_reason"][..., 0]
    term = nxt["terminated"][..., 0]
    assert torch.all(reason[term] > 0) and torch.all(reason[~term] == 0)
    # the step after a done starts a fresh episode
    assert torch.all(td["humanoid", "observation"][:, 1:][nxt["done"][:, :-1, 0]].isfinite())


def test_seeding_and_config_alternative():
    def roll(env):
        env.set_seed(5)
        return env.rollout(6, break_when_any_done=False)["next", "humanoid", "observation"]

    env = CoopCarryTorchEnv(num_worlds=2, num_agents=2)
    a, b = roll(env), roll(env)
    assert torch.equal(a, b)
    env.set_seed(6)
    assert not torch.equal(a, env.rollout(6, break_when_any_done=False)["next", "humanoid", "observation"])

    cfg = CarryConfig(object="box", num_agents=3, mass=(5.0, 5.0))
    env = CoopCarryTorchEnv(num_worlds=2, config=cfg)
    assert env.n_agents == 3 and env.config is cfg
    with pytest.raises(ValueError, match="either config"):
        CoopCarryTorchEnv(num_worlds=2, config=cfg, mass=(1.0, 2.0))
    with pytest.raises(ValueError, match="disagrees"):
        CoopCarryTorchEnv(num_worlds=2, num_agents=2, config=cfg)


def test_importing_the_envs_does_not_import_torch():
    code = "import sys, coohoi_envs, coohoi_envs.coop_carry_v0; assert 'torch' not in sys.modules, 'torch imported'"
    subprocess.run([sys.executable, "-c", code], check=True)
