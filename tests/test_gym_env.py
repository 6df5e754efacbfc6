"""Gymnasium faces of the carry core (issue 2, SPEC §9)."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode

import coohoi_envs  # noqa: F401  (registers the ids)
from coohoi_envs.faces.gym_env import TERM_KEYS
from coohoi_envs.humanoid import standing_action

SPEC_INFO_KEYS = set(TERM_KEYS) | {"success", "distance_to_target", "amp_obs"}
# check_env's soft checks that this env trips by design; any other warning fails the test
EXPECTED_WARNINGS = (
    "A Box observation space minimum value is -infinity",  # the features of SPEC §4 are unbounded
    "A Box observation space maximum value is infinity",
    "render_mode='human' needs a display",  # headless machines: check_env tries the human mode too
)


def check_env_strict(env):
    """``check_env`` with every warning recorded (no blanket filter): only the expected ones pass."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    unexpected = [f"{w.category.__name__}: {w.message}" for w in caught
                  if not any(e in str(w.message) for e in EXPECTED_WARNINGS)]
    assert unexpected == [], "check_env warned:\n" + "\n".join(unexpected)
    return [str(w.message) for w in caught]


def test_check_env_passes():
    env = gym.make("CooHOI-Carry-v0", render_mode="rgb_array")
    seen = check_env_strict(env.unwrapped)
    assert any("infinity" in m for m in seen)  # the soft checks ran and were seen
    env.close()


def test_spaces_layout_and_info_ranges():
    env = gym.make("CooHOI-Carry-v0")
    assert env.observation_space.shape == (298,) and env.observation_space.dtype == np.float32
    assert env.action_space.shape == (28,) and env.action_space.low.min() == -1 and env.action_space.high.max() == 1
    lay = env.unwrapped.obs_layout
    assert lay["root_height"] == slice(0, 1) and lay["stand_point"] == slice(295, 298)
    assert env.metadata["render_fps"] == 30
    obs, info = env.reset(seed=3)
    assert SPEC_INFO_KEYS <= set(info)
    for _ in range(5):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        assert obs.shape == (298,) and obs.dtype == np.float32 and np.all(np.isfinite(obs))
        assert 0.0 <= r <= 1.0
        for k in TERM_KEYS:
            assert 0.0 <= info[k] <= 1.0, k
        assert info["amp_obs"].shape == (105,)
        assert info["distance_to_target"] >= 0 and isinstance(info["success"], bool)
    # the root height in the observation is the pelvis height
    assert 0.2 < obs[lay["root_height"]][0] < 1.2


def _rollout(env, seed, n=20):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [obs]
    for _ in range(n):
        obs, r, *_ = env.step(rng.uniform(-1, 1, 28).astype(np.float32))
        out.append(obs)
        out.append(np.array([r], np.float32))
    return np.concatenate(out)


def test_seeding_reproduces_bit_for_bit():
    env = gym.make("CooHOI-Carry-v0")
    a = _rollout(env, 7)
    b = _rollout(env, 7)
    c = _rollout(env, 8)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_reset_distances_follow_config():
    env = gym.make("CooHOI-Carry-v0", agent_distance=(3.0, 3.0), target_distance=(5.0, 5.0), size_scale=(1.0, 1.0))
    for seed in range(3):
        env.reset(seed=seed)
        core = env.unwrapped.core
        root = core._xpos[0, core.idx.body[0, 0]]
        obj = core._xpos[0, core.idx.object_body]
        assert np.linalg.norm((root - obj)[:2]) == pytest.approx(3.0, abs=1e-6)
        assert np.linalg.norm((core.target_pos[0] - obj)[:2]) == pytest.approx(5.0, abs=1e-6)
        assert obj[2] == pytest.approx(0.25, abs=1e-3)  # resting on the floor


def test_vector_env_shapes_autoreset_and_seeding():
    venv = gym.make_vec("CooHOI-Carry-v0", num_envs=4, max_episode_steps=5)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    assert venv.observation_space.shape == (4, 298) and venv.action_space.shape == (4, 28)
    obs, info = venv.reset(seed=11)
    assert obs.shape == (4, 298) and info["amp_obs"].shape == (4, 105)
    zeros = np.tile(standing_action(), (4, 1))  # straight elbows and knees: stands a while
    for t in range(5):
        obs, rew, term, trunc, info = venv.step(zeros)
        assert rew.shape == (4,) and term.dtype == bool
    assert trunc.all() and "final_obs" in info and info["_final_obs"].all()
    # same-step autoreset: the returned observation starts the next episode
    assert not np.array_equal(obs, info["final_obs"])
    assert np.all(venv.unwrapped.core.steps == 0)
    first = venv.reset(seed=11)[0]
    again = venv.reset(seed=11)[0]
    assert np.array_equal(first, again)


def test_vector_env_matches_single_env_for_one_world():
    single = gym.make("CooHOI-Carry-v0")
    venv = gym.make_vec("CooHOI-Carry-v0", num_envs=1)
    o1, _ = single.reset(seed=5)
    o2, _ = venv.reset(seed=5)
    np.testing.assert_array_equal(o1, o2[0])
    a = np.random.default_rng(0).uniform(-1, 1, 28).astype(np.float32)
    np.testing.assert_array_equal(single.step(a)[0], venv.step(a[None])[0][0])


def test_rgb_render_shows_frame():
    env = gym.make("CooHOI-Carry-v0", render_mode="rgb_array", render_width=96, render_height=64)
    env.reset(seed=0)
    img = env.render()
    assert img.shape == (64, 96, 3) and img.dtype == np.uint8 and img.std() > 5
    env.close()


@pytest.mark.parametrize("env_id", ["CooHOI-Carry-Table-v0", "CooHOI-Carry-Armchair-v0", "CooHOI-Carry-HighStool-v0"])
def test_furniture_ids_pass_check_env_and_randomise_size_per_world(env_id):
    env = gym.make(env_id)
    check_env_strict(env.unwrapped)
    assert env.unwrapped.core.asset.name == env_id.split("-")[2].lower().replace("highstool", "high_stool")
    venv = gym.make_vec(env_id, num_envs=4)
    venv.reset(seed=0)
    core = venv.unwrapped.core
    assert len(set(np.round(core.scale, 6))) == 4  # every world its own size
    radii = [core.batch.get_model(w).geom_rbound[core.idx.object_geoms] for w in range(4)]
    np.testing.assert_allclose(radii[1] / radii[0], core.scale[1] / core.scale[0])
    obs, *_ = venv.step(np.zeros((4, 28), np.float32))
    assert np.all(np.isfinite(obs))


def _vector_rollout(venv, seed, steps=12):
    """Everything a vector rollout returns (observations, rewards, flags, infos) under seeded
    random actions; episodes of 4 steps, so same-step autoresets happen inside it."""
    obs, info = venv.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [obs, info["amp_obs"], info["distance_to_target"]]
    for _ in range(steps):
        obs, rew, term, trunc, info = venv.step(rng.uniform(-1, 1, venv.action_space.shape).astype(np.float32))
        out += [obs, rew, term, trunc, info["amp_obs"], info["distance_to_target"], info["success"]]
        for k in TERM_KEYS:
            out.append(info[k])
        if "final_obs" in info:
            out += [info["_final_obs"], np.stack([o for o in info["final_obs"][info["_final_obs"]]])]
    return [np.array(x, copy=True) for x in out]


def test_vector_env_seeding_reproduces_whole_rollouts():
    """docs/env.md: "bit for bit" — every step's outputs, through autoresets, not only reset observations."""
    venv = gym.make_vec("CooHOI-Carry-v0", num_envs=3, max_episode_steps=4)
    a = _vector_rollout(venv, 7)
    b = _vector_rollout(venv, 7)  # the same instance, re-seeded
    c = _vector_rollout(gym.make_vec("CooHOI-Carry-v0", num_envs=3, max_episode_steps=4), 7)  # a fresh one
    assert len(a) == len(b) == len(c)
    for i, (x, y, z) in enumerate(zip(a, b, c)):
        assert x.dtype == y.dtype and np.array_equal(x, y) and np.array_equal(x, z), f"output {i} differs"
    d = _vector_rollout(venv, 8)
    assert not all(np.array_equal(x, y) for x, y in zip(a, d) if x.shape == y.shape)
    # the rollout crossed episode boundaries (the case a reset-only check misses)
    assert sum(1 for x in a if x.dtype == bool and x.ndim == 1 and x.any()) > 0
