"""The evaluation table checked on episodes whose outcome is known (issue 17 part 1, SPEC §6).

- the target placed on the object: an untouched box succeeds (SR 100 %, precision ~0 cm);
- the target out of reach: SR 0 %, precision NAN;
- a forced physics fault is a failed episode, even where the state it resets to "succeeds";
- every world runs a fixed quota, so short failed episodes are not over-represented;
- the observation-noise level is the std actually added, measured against a noise-free
  observation of the same state (a twin core given the noisy core's full state).
"""

from dataclasses import replace

import numpy as np
import pytest

torch = pytest.importorskip("torch")  # the baselines extra; conftest fails the run when it is missing
pytest.importorskip("torchrl")

from coohoi_baselines.amp.config import preset  # noqa: E402
from coohoi_baselines.amp.trainer import AmpTrainer  # noqa: E402
from coohoi_baselines.common.evaluation import run_episodes, summarise  # noqa: E402
from coohoi_envs.config import CarryConfig  # noqa: E402
from coohoi_envs.core import REASONS, CarryCore  # noqa: E402
from coohoi_envs.terms.observations import HUMANOID_STATE_DIM, TASK_DIM  # noqa: E402
from coohoi_envs.faces.torchrl_env import CoopCarryTorchEnv  # noqa: E402
from coohoi_envs.humanoid import standing_action  # noqa: E402

TASK = slice(HUMANOID_STATE_DIM, HUMANOID_STATE_DIM + TASK_DIM)
# the humanoid stands 6 m away: in a few control steps nothing can touch the box
ON_OBJECT = {"target_distance": (0.0, 0.0), "agent_distance": (6.0, 6.0), "max_episode_steps": 5}
OUT_OF_REACH = {"target_distance": (8.0, 8.0), "agent_distance": (6.0, 6.0), "max_episode_steps": 5}
PHYSICS = REASONS.index("physics")


def stand(td):
    """Straight elbows and knees (the deterministic 'policy' of the env-level tests)."""
    B, N = td.batch_size[0], td.get(("humanoid", "observation")).shape[1]
    a = torch.from_numpy(standing_action()).expand(B, N, 28).clone()
    td.set(("humanoid", "action"), a)
    return td


def single_env(num_worlds, **kw):
    return CoopCarryTorchEnv(num_worlds=num_worlds, num_agents=1, object="box", **kw)


class FaultyBatch:
    """``mujoco.batch.Batch`` whose ``step`` leaves NaN velocities in ``worlds`` on the given calls
    (all calls when ``calls`` is None): the core must see a physics fault there."""

    def __init__(self, core, worlds, calls=None):
        self._batch, self._core, self.worlds, self.calls, self.n = core.batch, core, list(worlds), calls, 0

    def step(self, *args, **kwargs):
        out = self._batch.step(*args, **kwargs)
        self.n += 1
        if self.calls is None or self.n in self.calls:
            self._core._qvel[self.worlds, 0] = np.nan
        return out

    def __getattr__(self, name):
        return getattr(self._batch, name)


@pytest.fixture(scope="module")
def amp_run(tmp_path_factory):
    """An untrained tiny AMP checkpoint: its policy's actions do not matter for these outcomes."""
    out = tmp_path_factory.mktemp("amp_eval")
    tr = AmpTrainer(preset("tiny", seed=3, env_kwargs={"max_episode_steps": 5}), out, tensorboard=False)
    tr.save()
    tr.close()
    return out


# ---------------------------------------------------------------- success and precision
def test_untouched_box_on_its_target_succeeds_with_zero_precision(amp_run):
    from coohoi_baselines.amp.evaluate import evaluate_amp

    rows = evaluate_amp(amp_run, episodes=6, seeds=2, env_overrides=ON_OBJECT, device="cpu", progress=False)
    assert rows[0]["Success Rate (%)"] == "100.00"
    assert 0.0 <= float(rows[0]["Precision (cm)"]) < 0.5  # the box only settles (< 5 mm)
    assert rows[0]["Distance (m)"] == "0"


def test_stochastic_evaluation_samples_and_is_labelled(amp_run):
    """Deterministic evaluation applies the policy's mean; --stochastic samples around it (the
    training-time behaviour), and its rows say so."""
    from coohoi_baselines.amp.evaluate import evaluate_amp, load_policy
    from coohoi_baselines.common.checkpoint import load_checkpoint
    from coohoi_baselines.common.envs import make_env

    policy, actor = load_policy(load_checkpoint(amp_run))
    env = make_env("CooHOI-Carry-v0", 2, 1, "cpu", None, max_episode_steps=5)
    gaps = {}
    for stochastic in (False, True):
        seen = []

        def spy(td, seen=seen):
            td = actor(td)
            loc, _ = policy(td.get(("humanoid", "observation")))
            seen.append((td.get(("humanoid", "action")) - loc).abs().max().item())
            return td

        run_episodes(env, spy, 2, seed=1, stochastic=stochastic)
        gaps[stochastic] = max(seen)
    assert gaps[False] < 1e-6 < 1e-3 < gaps[True]  # σ ≈ 0.055 around the mean
    rows = evaluate_amp(amp_run, episodes=2, seeds=1, env_overrides=ON_OBJECT, device="cpu", progress=False,
                        reference=False, stochastic=True)
    assert rows[0]["Method"].endswith("(stochastic actions)")


def test_unreachable_target_fails_every_episode(amp_run):
    from coohoi_baselines.amp.evaluate import evaluate_amp

    rows = evaluate_amp(amp_run, episodes=6, seeds=2, env_overrides=OUT_OF_REACH, device="cpu", progress=False)
    assert rows[0]["Success Rate (%)"] == "0.00" and rows[0]["Precision (cm)"] == "NAN"
    assert rows[0]["Distance (m)"] == "8"


def test_episode_stats_of_known_outcomes():
    env = single_env(4, **ON_OBJECT)
    stats = run_episodes(env, stand, episodes=8, seed=0)
    assert stats.success.shape == (8,) and stats.success.all()
    assert np.all(stats.distance < 0.005) and np.all(stats.reason == 0)  # all ran to the time limit
    s = summarise([stats])
    assert s["episodes"] == 8 and s["success_rate"] == 100.0 and 0.0 <= s["precision_cm"] < 0.5
    assert s["fall_rate"] == 0.0
    far = run_episodes(single_env(4, **OUT_OF_REACH), stand, episodes=8, seed=0)
    assert not far.success.any() and np.allclose(far.distance, 8.0, atol=0.01)
    s = summarise([stats, far])  # two "seeds": 50 %, spread 50, precision from the successes only
    assert s["success_rate"] == 50.0 and s["success_rate_std"] == 50.0 and s["precision_cm"] < 0.5


def test_success_radius_decides_a_box_30_cm_from_its_target():
    near = dict(ON_OBJECT, target_distance=(0.3, 0.3))
    default = run_episodes(single_env(2, **near), stand, episodes=2, seed=0)  # success_radius 0.2
    assert not default.success.any() and np.allclose(default.distance, 0.3, atol=0.005)
    wide = run_episodes(single_env(2, success_radius=0.4, **near), stand, episodes=2, seed=0)
    assert wide.success.all()


def test_env_reports_success_at_the_target():
    env = single_env(2, **ON_OBJECT)
    td = env.reset()
    td = env.rand_step(td)
    info = td.get(("next", "humanoid", "info"))
    assert bool((info.get("success") > 0).all()) and float(info.get("distance_to_target").max()) < 0.2


# ---------------------------------------------------------------- physics faults
def test_forced_physics_fault_is_a_failed_episode():
    env = single_env(2, **ON_OBJECT)
    env.core.batch = FaultyBatch(env.core, worlds=[0], calls={2})  # world 0 breaks on its 2nd step
    seen = []
    step = env.step

    def spy(td):  # the env's own view of the faulted step: reason "physics", and success True
        out = step(td)
        info = out.get(("next", "humanoid", "info"))
        seen.append((int(info.get("termination_reason")[0, 0]), bool(info.get("success")[0, 0] > 0)))
        return out

    env.step = spy
    stats = run_episodes(env, stand, episodes=4, seed=1)
    assert seen[1] == (PHYSICS, True)  # the reset world's new state sits on its target ...
    # ... yet the evaluator counts a failure: world 0's episodes first, then world 1's
    assert stats.reason.tolist() == [PHYSICS, 0, 0, 0]
    assert stats.success.tolist() == [False, True, True, True]
    assert summarise([stats])["success_rate"] == 75.0


def test_fixed_quota_per_world_keeps_short_failures_from_dominating():
    """World 0 faults at every step (1-step failed episodes), world 1 runs 5-step successes. With a
    quota of 3 episodes per world the rate is 50 %; counting episodes as they come would give
    about 1 in 6."""
    env = single_env(2, **ON_OBJECT)
    env.core.batch = FaultyBatch(env.core, worlds=[0])
    stats = run_episodes(env, stand, episodes=6, seed=2)
    assert stats.success.size == 6
    assert sorted(stats.reason.tolist()) == [0, 0, 0, PHYSICS, PHYSICS, PHYSICS]
    assert summarise([stats])["success_rate"] == 50.0
    # an odd count: the first world takes the extra episode
    stats = run_episodes(env, stand, episodes=5, seed=2)
    assert sorted(stats.reason.tolist()) == [0, 0, PHYSICS, PHYSICS, PHYSICS]


# ---------------------------------------------------------------- observation noise
def measured_noise(core: CarryCore) -> tuple[float, float, float]:
    """(std, mean) of the noise on the task features of ``core``'s current state, against a
    noise-free twin given the same full state, and the largest difference elsewhere."""
    twin = CarryCore(replace(core.cfg, obs_noise_std=0.0), num_worlds=core.B, seed=0)
    twin.set_state(core.get_state())
    noisy, clean = core.compute(rewards=False).obs, twin.compute(rewards=False).obs
    d = (noisy - clean).astype(np.float64)
    other = np.delete(d, np.r_[TASK], axis=-1)
    return float(d[..., TASK].std()), float(d[..., TASK].mean()), float(np.abs(other).max())


@pytest.mark.parametrize("std", [0.01, 0.04])
def test_noise_std_is_the_configured_one_through_the_env(std):
    env = single_env(64, obs_noise_std=std, seed=4)
    clean_env = single_env(64, obs_noise_std=0.0, seed=4)  # the noise has its own generator
    td, td0 = env.reset(), clean_env.reset()
    for _ in range(2):  # at reset and after a step: same physics, noise on g only
        d = (td.get(("humanoid", "observation")) - td0.get(("humanoid", "observation"))).double().numpy()
        n = d[..., TASK].size  # 64 worlds x 75 features
        assert d[..., TASK].std() == pytest.approx(std, rel=0.06)
        assert abs(d[..., TASK].mean()) < 5 * std / np.sqrt(n)
        np.testing.assert_array_equal(np.delete(d, np.r_[TASK], axis=-1), 0.0)  # the humanoid state is exact
        td, td0 = env.step(stand(td))["next"], clean_env.step(stand(td0))["next"]
    s, m, other = measured_noise(env.core)  # the same through a twin given the state
    assert s == pytest.approx(std, rel=0.06) and other == 0.0


def test_evaluator_applies_level_times_unit(amp_run, monkeypatch):
    from coohoi_baselines.amp import evaluate as amp_eval

    measured = {}
    real = amp_eval.run_episodes

    def spy(env, actor, episodes, seed, **kw):
        env.reset()
        measured.setdefault(env.config.obs_noise_std, measured_noise(env.core))
        return real(env, actor, episodes, seed, **kw)

    monkeypatch.setattr(amp_eval, "run_episodes", spy)
    rows = amp_eval.evaluate_amp(amp_run, episodes=64, seeds=1, obs_noise=[0, 3], noise_unit=0.01,
                                 env_overrides={"max_episode_steps": 2}, device="cpu", progress=False)
    assert [r["Obs. noise"] for r in rows] == ["0", "3"]
    assert sorted(measured) == [0.0, 0.03]
    assert measured[0.0][0] == 0.0
    s, m, other = measured[0.03]
    assert s == pytest.approx(0.03, rel=0.06) and other == 0.0


def test_noise_free_core_is_exactly_its_twin():
    core = CarryCore(CarryConfig(), num_worlds=4, seed=1)
    core.reset()
    s, m, other = measured_noise(core)
    assert s == 0.0 and m == 0.0 and other == 0.0


def test_evaluation_runs_on_specs_env_whatever_the_training_only_fields():
    """A run trained with drop_termination is evaluated (and exported) without it: SPEC §6's env."""
    from coohoi_envs.config import TRAINING_ONLY_FIELDS, CarryConfig, evaluation_kwargs

    kw = evaluation_kwargs({"max_episode_steps": 9, "drop_termination": True})
    assert kw == {"max_episode_steps": 9}
    assert all(getattr(CarryConfig(**kw), k) == v for k, v in TRAINING_ONLY_FIELDS.items())
