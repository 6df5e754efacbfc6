"""coohoi_envs.scripted.episodes: the one-episode-per-world loop the core-level diagnostics share."""

import numpy as np

from coohoi_envs.config import PRESETS, CarryConfig
from coohoi_envs.core import CarryCore
from coohoi_envs.scripted.episodes import episode_steps, hold_start_pose


def test_live_is_the_worlds_not_yet_ended_and_the_loop_stops_at_the_episode_length():
    core = CarryCore(CarryConfig(**dict(PRESETS["easy_aligned"], max_episode_steps=120)), num_worlds=8, seed=0)
    core.reset()
    rng = np.random.default_rng(0)
    steps = list(episode_steps(core, lambda obs, c: rng.uniform(-1, 1, (len(obs), 28)).astype(np.float32), 500))
    assert [s.t for s in steps] == list(range(120))  # capped at the episode's length
    before = np.zeros(8, bool)
    for s in steps:
        np.testing.assert_array_equal(s.live, ~before)
        ended = s.result.terminated | s.result.truncated
        np.testing.assert_array_equal(s.done, before | (s.live & ended))
        before = s.done
    assert steps[-1].done.all()  # truncated at the last step if not ended before
    early = [s.t for s in steps if (s.done & ~steps[-1].live).any()]
    assert early and early[0] < 119  # random actions end some episodes early (falls): those go dead


def test_hold_start_pose_keeps_the_start_targets():
    core = CarryCore(CarryConfig(start_mix={"grip": 1.0}, **PRESETS["easy_aligned"]), num_worlds=4, seed=1)
    core.reset()
    act = hold_start_pose()
    first = act(None, core).copy()
    for s in episode_steps(core, act, 10):
        pass
    np.testing.assert_array_equal(act(None, core), first)  # fixed at the first call, not re-read
    assert first.shape == (4, 28) and np.all(np.abs(first) <= 1.0)
