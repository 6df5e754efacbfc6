"""AMP feature stacking across steps respects episode boundaries; env snapshots restore bit-exactly."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")

from coohoi_baselines.common.collect import AMP_KEY, AMP_STACK_KEY, AmpHistory, RolloutCollector  # noqa: E402
from coohoi_baselines.common.env_state import get_env_state, set_env_state  # noqa: E402
from coohoi_baselines.common.envs import make_env  # noqa: E402


class RandomPolicy:
    def __call__(self, td):
        B = td.batch_size[0]
        td.set(("humanoid", "action"), torch.rand(B, 1, 28) * 2 - 1)
        return td


def test_stacks_use_final_frames_and_restart_after_done():
    env = make_env("CooHOI-Carry-v0", 3, seed=0, max_episode_steps=4)
    col = RolloutCollector(env, RandomPolicy(), amp_steps=3)
    col.reset()
    first = col.td.get(AMP_KEY).clone()
    td = col.collect(10)
    stack = td.get(AMP_STACK_KEY).reshape(3, 10, 1, 3, 105)  # (B, T, N, K, F)
    nxt = td.get(("next",) + AMP_KEY)  # a_{t+1}, the final frame at a done step
    done = td.get(("next", "done"))[..., 0]
    assert torch.equal(stack[:, :, :, -1], nxt)  # newest frame is this transition's next frame
    assert torch.equal(stack[:, 0, :, 0], first) and torch.equal(stack[:, 0, :, 1], first)  # repeated start
    for b in range(3):
        for t in range(1, 10):
            if done[b, t - 1]:  # a new episode: its history is its first frame repeated
                start = td.get(AMP_KEY)[b, t]
                assert torch.equal(stack[b, t, :, 0], start) and torch.equal(stack[b, t, :, 1], start)
            else:  # the same episode: frames shift by one
                assert torch.equal(stack[b, t, :, :-1], stack[b, t - 1, :, 1:])
    assert done.any()


def test_history_requires_a_transition():
    with pytest.raises(ValueError):
        AmpHistory(1)


def test_env_snapshot_restores_bit_exactly():
    kw = dict(max_episode_steps=7, obs_noise_std=0.01)
    env = make_env("CooHOI-Carry-v0", 4, seed=1, **kw)
    col = RolloutCollector(env, RandomPolicy(), amp_steps=2)
    col.collect(9)
    snap, cstate = get_env_state(env), col.state_dict()
    torch.manual_seed(5)
    want = col.collect(12)
    env2 = make_env("CooHOI-Carry-v0", 4, seed=99, **kw)
    col2 = RolloutCollector(env2, RandomPolicy(), amp_steps=2)
    set_env_state(env2, snap)
    col2.load_state_dict(cstate)
    torch.manual_seed(5)
    got = col2.collect(12)
    for key in (("next", "humanoid", "observation"), ("next", "humanoid", "reward"), AMP_STACK_KEY, ("next", "done")):
        assert torch.equal(want.get(key), got.get(key)), key
    assert np.array_equal(env.core._qpos, env2.core._qpos)
