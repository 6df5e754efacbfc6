"""PettingZoo face of the cooperative carry (issue 4, SPEC §5, §6, §9)."""

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pettingzoo
import pytest
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test
from pettingzoo.test.state_test import state_test

import coohoi_envs  # noqa: F401  (registers the ids)
from coohoi_envs import coop_carry_v0
from coohoi_envs.faces.coop_common import INFO_KEYS, TERM_KEYS, TerminationReason
from coohoi_envs.humanoid import standing_action

# 40-step episodes keep PettingZoo's 1000-cycle loops short (random actions fall in ~15-30 steps)
SHORT = dict(max_episode_steps=40)
# N=3 on the long box uses both ends and one side handle (objects.assign_handles)
N_AGENTS = [1, 2, 3, 4]


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*infinity.*")  # unbounded Box spaces, by design
        yield


@pytest.mark.parametrize("n", N_AGENTS)
def test_parallel_api(n):
    env = coop_carry_v0.parallel_env(num_agents=n, **SHORT)
    parallel_api_test(env, num_cycles=1000)
    assert env.possible_agents == [f"humanoid_{i}" for i in range(n)]
    assert env.agents == []  # the episode ended: the agent list empties as PettingZoo expects


@pytest.mark.parametrize("n", N_AGENTS)
def test_parallel_seed(n):
    parallel_seed_test(lambda: coop_carry_v0.parallel_env(num_agents=n, **SHORT))


@pytest.mark.parametrize("n", N_AGENTS)
def test_state(n):
    state_test(coop_carry_v0.env(num_agents=n, **SHORT), coop_carry_v0.parallel_env(num_agents=n, **SHORT))
    env = coop_carry_v0.parallel_env(num_agents=n, **SHORT)
    obs, _ = env.reset(seed=1)
    rng = np.random.default_rng(0)
    for _ in range(5):
        s = env.state()
        assert s.shape == env.state_space.shape == (n * 298,) and s.dtype == np.float32
        assert np.array_equal(s, np.concatenate([obs[a] for a in env.possible_agents]))
        obs, *_ = env.step({a: rng.uniform(-1, 1, 28) for a in env.agents})


def test_aec_api():
    api_test(coop_carry_v0.env(num_agents=2, **SHORT), num_cycles=100)
    assert isinstance(coop_carry_v0.raw_env(), pettingzoo.AECEnv)


def test_registry_and_metadata():
    env = pettingzoo.make("parallel", "coohoi/coop_carry_v0")
    assert isinstance(env, coop_carry_v0.CoopCarryParallelEnv)
    assert env.config.num_agents == 2 and env.core.asset.name.startswith("long_box")
    assert env.config.mass == (15.0, 40.0) and env.config.agent_distance == (2.0, 20.0)
    md = env.metadata
    assert md["name"] == "coop_carry_v0" and md["is_parallelizable"] is True
    assert md["render_fps"] == 30 and "rgb_array" in md["render_modes"]
    assert pettingzoo.make("parallel", "coohoi/coop_carry_v0", max_cycles=9).config.max_episode_steps == 9
    a = env.possible_agents[0]
    assert env.observation_space(a) is env.observation_space(a) and env.action_space(a) is env.action_space(a)
    assert env.observation_space(a).shape == (298,) and env.action_space(a).shape == (28,)
    assert env.obs_layout["stand_point"] == slice(295, 298)
    with pytest.raises(ValueError, match="unknown config"):
        coop_carry_v0.parallel_env(num_agent=3)


def test_single_agent_reproduces_gym_env():
    """N=1 with the box is CooHOI-Carry-v0, bit for bit, for the same seed and actions."""
    genv = gym.make("CooHOI-Carry-v0").unwrapped
    penv = coop_carry_v0.parallel_env(num_agents=1, object="box")
    rng = np.random.default_rng(5)
    for seed in (3, 4):
        g_obs, g_info = genv.reset(seed=seed)
        p_obs, p_info = penv.reset(seed=seed)
        assert np.array_equal(g_obs, p_obs["humanoid_0"])
        for _ in range(25):
            act = rng.uniform(-1, 1, 28).astype(np.float32)
            g_obs, g_r, g_term, g_trunc, g_info = genv.step(act)
            p_obs, p_r, p_term, p_trunc, p_info = penv.step({"humanoid_0": act})
            assert np.array_equal(g_obs, p_obs["humanoid_0"])
            assert g_r == p_r["humanoid_0"] and g_term == p_term["humanoid_0"] and g_trunc == p_trunc["humanoid_0"]
            for k in TERM_KEYS + ("success", "distance_to_target"):
                assert g_info[k] == p_info["humanoid_0"][k], k
            assert np.array_equal(g_info["amp_obs"], p_info["humanoid_0"]["amp_obs"])
            if g_term or g_trunc:
                assert p_info["humanoid_0"]["termination_reason"] == g_info.get("termination_reason", "")
                break


def test_rewards_infos_and_shared_reward():
    env = coop_carry_v0.parallel_env(num_agents=2)
    obs, infos = env.reset(seed=2)
    for a in env.agents:
        assert set(infos[a]) == set(INFO_KEYS)
    assert {infos[a]["handle"] for a in env.agents} == {0, 1}  # one handle per end of the long box
    zero = {a: np.zeros(28, np.float32) for a in env.agents}
    obs, rew, term, trunc, infos = env.step(zero)
    i0, i1 = infos["humanoid_0"], infos["humanoid_1"]
    assert set(i0) == set(INFO_KEYS) and i0["amp_obs"].shape == (105,)
    # shared target and object terms, own walk/held terms
    assert i0["reward_carry"] == i1["reward_carry"] and i0["reward_lift"] == i1["reward_lift"]
    assert i0["reward_held"] != i1["reward_held"]
    assert i0["success"] == i1["success"] and i0["distance_to_target"] == i1["distance_to_target"]
    for a in env.possible_agents:
        assert 0.0 <= rew[a] <= 1.0 and rew[a] == infos[a]["reward_task"]
    assert rew["humanoid_0"] != rew["humanoid_1"]

    shared = coop_carry_v0.parallel_env(num_agents=2, shared_reward=True)
    shared.reset(seed=2)
    _, srew, *_ = shared.step(zero)
    assert srew["humanoid_0"] == srew["humanoid_1"] == pytest.approx((rew["humanoid_0"] + rew["humanoid_1"]) / 2)


def test_one_fall_ends_all_and_truncation():
    env = coop_carry_v0.parallel_env(num_agents=3)
    env.reset(seed=0)
    stand = standing_action()  # straight elbows and knees
    for _ in range(3):  # past the termination grace steps, everyone standing
        obs, rew, term, trunc, infos = env.step({a: stand for a in env.agents})
    assert len(env.agents) == 3 and not any(term.values())
    # force the fall rather than hope for one: humanoid_2 lies on the floor, face down
    core = env.core
    r = core.idx.root_qpos[2]
    core._qpos[0, r + 2] = 0.15
    core._qpos[0, r + 3:r + 7] = [np.cos(np.pi / 4), 0.0, np.sin(np.pi / 4), 0.0]  # 90 deg about y
    core.batch.forward(np.array([0]))
    obs, rew, term, trunc, infos = env.step({a: stand for a in env.agents})
    assert env.agents == [] and all(term.values()) and not any(trunc.values())
    assert {str(i["termination_reason"]) for i in infos.values()} == {"fall"}
    assert env.step({}) == ({}, {}, {}, {}, {})  # a finished episode steps to nothing

    env = coop_carry_v0.parallel_env(num_agents=2, max_episode_steps=4)
    env.reset(seed=0)
    for t in range(4):
        obs, rew, term, trunc, infos = env.step({a: np.zeros(28) for a in env.agents})
        assert all(v == (t == 3) for v in trunc.values()) and not any(term.values())
    assert env.agents == [] and infos["humanoid_0"]["termination_reason"] == ""


def test_bad_actions_are_rejected():
    env = coop_carry_v0.parallel_env(num_agents=2)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="missing"):
        env.step({"humanoid_0": np.zeros(28)})
    with pytest.raises(ValueError, match="shape"):
        env.step({"humanoid_0": np.zeros(27), "humanoid_1": np.zeros(28)})
    with pytest.raises(ValueError, match="unknown agents"):
        env.step({"humanoid_0": np.zeros(28), "humanoid_1": np.zeros(28), "robot": np.zeros(28)})


def test_termination_reason_is_an_int_that_reads_as_a_name():
    r = TerminationReason(1)
    assert r == "fall" and r == 1 and str(r) == "fall" and r and not TerminationReason(0)
    assert pickle.loads(pickle.dumps(r)) == "fall"
    with pytest.raises(ValueError):
        TerminationReason(9)


def test_pickles_and_renders():
    env = coop_carry_v0.parallel_env(num_agents=2, render_mode="rgb_array", render_width=96, render_height=64)
    clone = pickle.loads(pickle.dumps(env))
    a, _ = env.reset(seed=11)
    b, _ = clone.reset(seed=11)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    frame = env.render()
    assert frame.shape == (64, 96, 3) and frame.dtype == np.uint8 and frame.std() > 1
    env.close()
