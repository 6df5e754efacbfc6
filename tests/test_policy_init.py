"""The actor's initial mean action (NetConfig.init_action): the standing pose stands, zero crouches."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")

from coohoi_baselines.common.networks import INIT_ACTIONS, NetConfig, PolicyNet  # noqa: E402
from coohoi_envs.config import PRESETS, CarryConfig  # noqa: E402
from coohoi_envs.core import CarryCore  # noqa: E402
from coohoi_envs.humanoid import DOF_NAMES, action_map, standing_action  # noqa: E402


@pytest.mark.parametrize("distribution", ["normal", "tanh_normal"])
def test_standing_init_means_the_standing_pose_targets(distribution):
    net = PolicyNet(298, 28, NetConfig(actor_hidden=(16,), init_action="standing", distribution=distribution))
    loc, _ = net(torch.zeros(5, 298))
    mean = loc if distribution == "normal" else torch.tanh(loc)
    targets = action_map().targets(mean.detach().numpy())
    np.testing.assert_allclose(targets, 0.0, atol=0.1)  # every hinge near 0: the default pose
    zero, _ = PolicyNet(298, 28, NetConfig(actor_hidden=(16,)))(torch.zeros(5, 298))
    assert zero.abs().max() < 0.2  # AMP/ASE's small initial actions
    legs, _ = PolicyNet(298, 28, NetConfig(actor_hidden=(16,), init_action="standing_legs"))(torch.zeros(5, 298))
    legs = legs.detach().numpy()
    knees, elbows = [i for i, n in enumerate(DOF_NAMES) if "knee" in n], [i for i, n in enumerate(DOF_NAMES) if "elbow" in n]
    np.testing.assert_allclose(action_map().targets(legs)[:, knees], 0.0, atol=0.1)  # straight knees
    np.testing.assert_allclose(legs[:, elbows], 0.0, atol=0.1)  # AMP's elbows, bent as holding starts need


def _fell_within(actions: np.ndarray, steps: int = 60) -> float:
    cfg = CarryConfig(**dict(PRESETS["easy_aligned"], start_mix={"default": 1.0}))
    core = CarryCore(cfg, num_worlds=4, seed=0)
    core.reset()
    fell = np.zeros(4, bool)
    for _ in range(steps):
        r = core.step(np.broadcast_to(actions, (4, 1, 28)).copy())
        fell |= r.terminated.reshape(4)
    return fell.mean()


def test_the_standing_pose_keeps_a_default_start_up_where_the_zero_action_does_not():
    assert _fell_within(standing_action()) == 0.0
    legs = INIT_ACTIONS["standing_legs"](28).numpy()
    assert _fell_within(legs) == 0.0  # the legs are what stands
    assert _fell_within(np.zeros(28, np.float32)) > 0.5  # knees and elbows bent ~80°: down within 2 s


def test_unknown_init_action_is_a_clear_error():
    with pytest.raises(ValueError, match="init_action='sitting'; choose one of"):
        NetConfig(init_action="sitting")


def test_leg_log_std_sets_the_legs_exploration_only():
    net = PolicyNet(298, 28, NetConfig(actor_hidden=(16,), leg_log_std=-5.3))
    _, scale = net(torch.zeros(3, 298))
    legs = np.array([any(j in n for j in ("hip", "knee", "ankle")) for n in DOF_NAMES])
    assert legs.sum() == 14  # two legs: hip (3), knee, ankle (3)
    np.testing.assert_allclose(scale[:, legs].numpy(), np.exp(-5.3), rtol=1e-6)
    np.testing.assert_allclose(scale[:, ~legs].numpy(), np.exp(-2.9), rtol=1e-6)  # AMP's elsewhere
    _, same = PolicyNet(298, 28, NetConfig(actor_hidden=(16,)))(torch.zeros(1, 298))
    np.testing.assert_allclose(same.numpy(), np.exp(-2.9), rtol=1e-6)
    with pytest.raises(ValueError, match="leg_log_std needs the humanoid's 28 actions, got act_dim=6"):
        PolicyNet(10, 6, NetConfig(actor_hidden=(4,), leg_log_std=-5.0))
