"""Scripted cooperative lift (issue 4 item 7, SPEC §8): two welded humanoids squeeze the 25 kg,
2 m long box at its ends, lift it and hold it 2 s. Uses the squeeze fixture of
``coohoi_envs.scripted.controller`` (pelvises welded: PD alone cannot balance, SPEC §2)."""

import numpy as np

from coohoi_envs.objects import make_object
from coohoi_envs.scripted.controller import SqueezeConfig, build_squeeze_world, run_squeeze


def test_two_humanoids_lift_and_hold_the_long_box():
    asset = make_object("long_box")
    world = build_squeeze_world(asset, num_agents=2, mass=25.0)
    assert tuple(world.handles) == (0, 1)  # one humanoid at each end
    cfg = SqueezeConfig()
    assert cfg.hold_time >= 2.0
    res = run_squeeze(world, cfg)
    assert res.ok
    assert res.min_hold_lift >= 0.2, res  # lifted by >= 0.2 m and kept there for the whole hold
    assert res.hold_slip < 0.05, res  # under 5 cm slip while held
    assert res.tilt_deg < 10.0, res  # both ends carried: the box stays level
    assert np.isfinite(res.mean_normal_force) and res.mean_normal_force > 0
