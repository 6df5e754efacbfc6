"""AMP feature stacking across steps respects episode boundaries; env snapshots restore bit-exactly."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")

from coohoi_baselines.common.collect import AMP_KEY, AMP_STACK_KEY, AmpHistory, RolloutCollector, stack_steps  # noqa: E402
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


def test_stack_steps_equals_torch_stack():
    # the collector's faster stack gives torch.stack's (B, T) tensordict: keys, dtypes, values, order
    from tensordict import TensorDict

    gen = torch.Generator().manual_seed(0)
    steps = [TensorDict({("humanoid", "observation"): torch.randn(5, 1, 7, generator=gen),
                         ("next", "done"): torch.rand(5, 1, generator=gen) < 0.5,
                         ("humanoid", "info", "step"): torch.randint(0, 9, (5, 1), generator=gen)}, [5])
             for _ in range(4)]
    got, want = stack_steps(steps), torch.stack(steps, dim=1)
    assert type(got) is type(want) and got.batch_size == want.batch_size == torch.Size([5, 4])
    assert set(got.keys(True, True)) == set(want.keys(True, True))
    for key in want.keys(True, True):
        assert got.get(key).dtype == want.get(key).dtype and torch.equal(got.get(key), want.get(key)), key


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


def test_env_snapshot_keeps_the_walk_end_ring():
    """The checkpoint's env state (tensors) carries the walk-end ring, so a resumed run's walk_end
    starts replay the same walks (docs/env.md)."""
    from coohoi_envs.config import PRESETS
    from coohoi_envs.starts.walk_end import record_walk_ends

    kw = dict(PRESETS["easy_aligned"], start_mix={"walk_end": 0.5, "default": 0.5}, max_episode_steps=5)
    env = make_env("CooHOI-Carry-v0", 4, seed=2, **kw)
    env.reset()
    record_walk_ends(env.core, np.arange(4))
    snap = get_env_state(env)
    assert all(isinstance(v, torch.Tensor) for v in snap["core"]["walk_ends"].values())  # weights_only-loadable
    env2 = make_env("CooHOI-Carry-v0", 4, seed=8, **kw)
    set_env_state(env2, snap)
    assert np.array_equal(env2.core.walk_ends.entries()[0], env.core.walk_ends.entries()[0])
    col, col2 = RolloutCollector(env, RandomPolicy(), amp_steps=2), RolloutCollector(env2, RandomPolicy(), amp_steps=2)
    col2.load_state_dict(col.state_dict())
    torch.manual_seed(3)
    want = col.collect(12)
    torch.manual_seed(3)
    got = col2.collect(12)
    assert torch.equal(want.get(("next", "humanoid", "observation")), got.get(("next", "humanoid", "observation")))
