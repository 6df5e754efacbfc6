"""Zero-glue third-party use of coop_carry_v0 (issue 4): the recipes of docs/marl_libraries.md.

TorchRL and SuperSuit+SB3 are installed here and always run; RLlib and BenchMARL skip with a
reason when absent (ray pins gymnasium 1.2.2 and BenchMARL 1.5.2 pins torchrl<0.12, so neither
is installed next to this project's pins; see the doc for how the RLlib recipe was run).
"""

import warnings

import numpy as np
import pytest

from coohoi_envs import coop_carry_v0

SHORT = dict(max_episode_steps=30)


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*PettingZoo in TorchRL is tested.*")
        warnings.filterwarnings("ignore", category=DeprecationWarning)
        yield


# ------------------------------------------------------------------ TorchRL PettingZooWrapper
@pytest.mark.parametrize("use_mask", [False, True])
def test_torchrl_pettingzoo_wrapper(use_mask):
    torch = pytest.importorskip("torch")
    pytest.importorskip("torchrl")
    from torchrl.envs.libs.pettingzoo import PettingZooWrapper
    from torchrl.envs.utils import check_env_specs

    from coohoi_envs.faces.torchrl_env import CoopCarryTorchEnv

    env = PettingZooWrapper(env=coop_carry_v0.parallel_env(num_agents=2, **SHORT), use_mask=use_mask,
                            return_state=True)
    assert env.group_map == {"humanoid": ["humanoid_0", "humanoid_1"]}
    check_env_specs(env)
    td = env.rollout(40, break_when_any_done=False)
    assert td["next", "humanoid", "observation"].shape == (40, 2, 298)
    assert td["next", "done"].any()  # episodes ended (fall or 30 steps) and were reset inside the rollout
    assert torch.equal(td["next", "state"], td["next", "humanoid", "observation"].reshape(40, -1))

    # same keys as the native batched env: code written against one runs on the other (SPEC §9)
    native = CoopCarryTorchEnv(num_worlds=1, num_agents=2)
    keys = lambda spec: set(spec.keys(True, True))  # noqa: E731
    extra = {("humanoid", "mask")} if use_mask else set()
    assert keys(env.full_observation_spec) == keys(native.full_observation_spec) | extra
    for name in ("full_action_spec", "full_reward_spec", "full_done_spec"):
        assert keys(getattr(env, name)) == keys(getattr(native, name)), name


# ------------------------------------------------------------------ SuperSuit + Stable-Baselines3
def test_supersuit_sb3_ppo():
    ss = pytest.importorskip("supersuit")
    sb3 = pytest.importorskip("stable_baselines3")

    env = coop_carry_v0.parallel_env(num_agents=2, max_episode_steps=50)
    venv = ss.pettingzoo_env_to_vec_env_v1(env)  # one vector slot per agent (parameter sharing)
    venv = ss.concat_vec_envs_v1(venv, 2, num_cpus=0, base_class="stable_baselines3")
    assert venv.num_envs == 4 and venv.observation_space.shape == (298,)
    # no seed= on PPO: SB3 would call venv.seed(), which SuperSuit's ConcatVecEnv lacks
    model = sb3.PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, policy_kwargs=dict(net_arch=[16]),
                    device="cpu", verbose=0)
    model.learn(total_timesteps=256)
    assert model.num_timesteps >= 256
    obs = venv.reset()
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (4, 28)
    venv.close()


@pytest.mark.slow
def test_supersuit_multiprocess_vec_env():
    """num_cpus > 0 sends the env to worker processes: it must pickle (EzPickle)."""
    ss = pytest.importorskip("supersuit")
    venv = ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(coop_carry_v0.parallel_env(**SHORT)), 2,
                                 num_cpus=2, base_class="stable_baselines3")
    venv.reset()
    for _ in range(40):
        obs, rew, done, infos = venv.step(np.zeros((4, 28), np.float32))
    assert obs.shape == (4, 298) and "distance_to_target" in infos[0]
    venv.close()


# ------------------------------------------------------------------ RLlib
def test_rllib_parallel_pettingzoo_env():
    pytest.importorskip("ray.rllib", reason="ray[rllib] not installed (it pins gymnasium 1.2.2)")
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv

    env = ParallelPettingZooEnv(coop_carry_v0.parallel_env(num_agents=2, max_episode_steps=20))
    obs, infos = env.reset(seed=0)
    assert set(obs) == {"humanoid_0", "humanoid_1"}
    for _ in range(25):
        obs, rew, term, trunc, infos = env.step({a: env.action_space[a].sample() for a in obs})
        if term["__all__"] or trunc["__all__"]:
            break
    assert term["__all__"] or trunc["__all__"]


@pytest.mark.slow
def test_rllib_ppo_one_iteration():
    ray = pytest.importorskip("ray", reason="ray[rllib] not installed (it pins gymnasium 1.2.2)")
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv
    from ray.tune.registry import register_env

    register_env("coop_carry", lambda cfg: ParallelPettingZooEnv(coop_carry_v0.parallel_env(**cfg)))
    config = (
        PPOConfig()
        .environment("coop_carry", env_config={"num_agents": 2, "max_episode_steps": 50})
        .multi_agent(policies={"humanoid"}, policy_mapping_fn=lambda agent_id, *args, **kwargs: "humanoid")
        .env_runners(num_env_runners=0)
        .training(train_batch_size=200, minibatch_size=100, num_epochs=1)
        .rl_module(model_config={"fcnet_hiddens": [32]})
    )
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    try:
        algo = config.build_algo()
        result = algo.train()
        assert result["env_runners"]["num_env_steps_sampled_lifetime"] >= 200
        algo.stop()
    finally:
        ray.shutdown()


# ------------------------------------------------------------------ BenchMARL
def _benchmarl():
    try:
        import benchmarl.environments  # noqa: F401
    except ImportError as err:  # absent, or 1.5.2 against torchrl 0.14 (SyncDataCollector moved)
        pytest.skip(f"BenchMARL unavailable with this torchrl: {err}")


def test_benchmarl_custom_task():
    _benchmarl()
    from benchmarl.environments.common import Task, TaskClass
    from torchrl.envs.utils import check_env_specs

    from coohoi_envs.faces.torchrl_env import CoopCarryTorchEnv

    class CoopCarryClass(TaskClass):  # the docs/marl_libraries.md recipe
        def get_env_fun(self, num_envs, continuous_actions, seed, device):
            return lambda: CoopCarryTorchEnv(num_worlds=num_envs, device=device, seed=seed, **self.config)

        def supports_continuous_actions(self):
            return True

        def supports_discrete_actions(self):
            return False

        def has_render(self, env):
            return False

        def max_steps(self, env):
            return env.config.max_episode_steps

        def group_map(self, env):
            return {"humanoid": [f"humanoid_{i}" for i in range(env.n_agents)]}

        def observation_spec(self, env):
            spec = env.observation_spec.clone()
            del spec["state"], spec["humanoid", "info"]
            return spec

        def info_spec(self, env):
            spec = env.observation_spec.clone()
            del spec["state"], spec["humanoid", "observation"]
            return spec

        def state_spec(self, env):
            return env.observation_spec.clone().select("state")

        def action_spec(self, env):
            return env.full_action_spec

        def action_mask_spec(self, env):
            return None

        @staticmethod
        def env_name():
            return "coohoi"

    class CoopCarryTask(Task):
        COOP_CARRY = None

        @staticmethod
        def associated_class():
            return CoopCarryClass

    task = CoopCarryTask.COOP_CARRY.get_task(config={"num_agents": 2, "max_episode_steps": 50})
    env = task.get_env_fun(num_envs=2, continuous_actions=True, seed=0, device="cpu")()
    check_env_specs(env)
    assert task.group_map(env) == {"humanoid": ["humanoid_0", "humanoid_1"]}
