"""Bad input gets a clear ValueError naming the value (issue 2 part 8)."""

import gymnasium as gym
import numpy as np
import pytest

import coohoi_envs  # noqa: F401
from coohoi_envs.config import CarryConfig
from coohoi_envs.scene import PhysicsConfig


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"mass": (-1.0, 3.0)}, "mass"),
        ({"mass": (5.0, 2.0)}, "low > high"),
        ({"size_scale": (1.0, float("nan"))}, "size_scale"),
        ({"object": "piano"}, "piano"),
        ({"init": "teleport"}, "teleport"),
        ({"max_episode_steps": 0}, "max_episode_steps"),
        ({"render_mode": "ascii"}, "ascii"),
        ({"obs_noise_std": -0.1}, "obs_noise_std"),
        ({"agent_distance": 3.0}, "agent_distance"),
        ({"num_agents": 7}, "num_agents"),
        ({"no_such_field": 1}, "no_such_field"),
        ({"drop_termination": "yes"}, "drop_termination"),
        ({"lean_termination": 1}, "lean_termination"),
        ({"lean_starts": ("default", "walk")}, "lean_starts"),
        ({"stance_height": (0.84, 0.45)}, "stance_height"),
        ({"stance_height": 0.84}, "stance_height"),
        ({"stance_reach": (0.3, 0.3)}, "stance_reach"),
        ({"lean_bodies": ("pelvis", "right_hand")}, "right_hand"),  # a grip body: not a lean
        ({"lean_bodies": ()}, "lean_bodies"),
        ({"lean_bodies": ("torso", "torso")}, "lean_bodies"),
        ({"fault_object_speed": -1.0}, "fault_object_speed"),
    ],
)
def test_bad_config_raises_naming_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        CarryConfig.from_kwargs(**kwargs)


def test_bad_config_through_gym_make():
    with pytest.raises(ValueError, match="mass"):
        gym.make("CooHOI-Carry-v0", mass=(-2.0, 1.0))


@pytest.mark.parametrize("kwargs, match", [({"timestep": 0.0}, "timestep"), ({"control_hz": 7.0}, "control_hz"),
                                           ({"cone": "round"}, "round"), ({"impratio": 0.5}, "impratio"),
                                           ({"jacobian": "banded"}, "banded")])
def test_bad_physics_config(kwargs, match):
    with pytest.raises(ValueError, match=match):
        PhysicsConfig(**kwargs)


def test_bad_actions():
    env = gym.make("CooHOI-Carry-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(27,\)"):
        env.step(np.zeros(27))
    with pytest.raises(ValueError, match="NaN"):
        a = np.zeros(28)
        a[4] = np.nan
        env.step(a)
    with pytest.raises(ValueError, match="inf"):
        env.step(np.full(28, np.inf))
    with pytest.raises(ValueError, match="dtype"):
        env.step(np.array(["a"] * 28))
    venv = gym.make_vec("CooHOI-Carry-v0", num_envs=2)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"\(2, 28\)"):
        venv.step(np.zeros((3, 28)))
