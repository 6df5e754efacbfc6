"""Reference-state init in the carry env (issue 5 part 4)."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import coohoi_envs  # noqa: F401
from coohoi_envs.config import CarryConfig
from coohoi_envs.core import CarryCore
from coohoi_envs.motions import DEFAULT_MOTION_SET, MotionClip, MotionLibrary, load_motion_set


def _library(name: str, start: float = 0.0) -> MotionLibrary:
    """A library of one bundled clip, from time ``start`` on."""
    entry = next(e for e in load_motion_set(DEFAULT_MOTION_SET) if e.path.stem == name)
    return MotionLibrary([MotionClip.load(entry.path).segment(start)])


def _hold_clip_targets(lib: MotionLibrary, mass: float, seconds: float = 1.0):
    """Reset 8 worlds from the library, hold the reset's PD targets (the clip pose); box heights."""
    cfg = CarryConfig(init="reference", mass=(mass, mass), termination_grace_steps=10_000)
    core = CarryCore(cfg, num_worlds=8, seed=0, motion_library=lib)
    core.reset()
    rest = core.asset.rest_height * core.scale
    # starts whose frame put a knee or forearm into the box were redone as default starts
    held = core._xpos[:, core.idx.object_body, 2] > rest + 0.3
    assert held.sum() >= 5
    hands = core._xpos[held][:, core.idx.body[0][[5, 8]]].mean(axis=1)
    off = hands - core._xpos[held, core.idx.object_body]
    assert np.all(np.linalg.norm(off[:, :2], axis=-1) < 0.02)  # box centred between the hands
    assert np.all(np.abs(off[:, 2]) < core.asset.half_extents[2] * core.scale[held])  # hands on its side faces
    amap = core._amap
    hold = (core._ctrl[:, core.idx.ctrl[0]] - amap.offset) / amap.scale
    heights = []
    for _ in range(int(round(seconds * 30))):
        core.step(hold[:, None])
        heights.append(core._xpos[held, core.idx.object_body, 2] - rest[held])
    return core, np.array(heights)


def test_reset_holding_box_keeps_it_up_under_clip_targets():
    # the standing hold at the end of the pick-up clip: humanoid and box stay up
    core, h = _hold_clip_targets(_library("pick_up", start=3.5), mass=5.0)
    assert h.min() > 0.4, f"box sank to {h.min():.2f} m above rest"
    assert np.all(core._qpos[:, 2] > 0.75)  # nobody fell


def test_reset_mid_carry_keeps_box_off_the_floor_for_one_second():
    # mid-gait frames: frozen targets stop the walk and the humanoid stumbles, the grip holds
    _, h = _hold_clip_targets(_library("carry_forward"), mass=5.0)
    assert h[0].min() > 0.5
    assert h.min() > 0.05, f"box reached {h.min():.3f} m above rest"


def test_reference_starts_are_free_of_penetration():
    core = CarryCore(CarryConfig(init="reference"), num_worlds=32, seed=1)
    core.reset()
    m = core.model
    obj_geoms = set(core.idx.object_geoms.tolist())
    for w in range(core.B):
        d = core.batch.get_data(w)
        mw = core.batch.get_model(w)
        mujoco.mj_forward(mw, d)
        for c in d.contact[: d.ncon]:
            pair = {int(c.geom1), int(c.geom2)}
            other = pair - obj_geoms
            if not (pair & obj_geoms) or not other or m.geom_bodyid[other.pop()] == 0:
                continue  # not a humanoid–object contact (the floor is body 0)
            names = {m.geom(g).name for g in pair}
            # hands (and the forearms by the wrists) press HOLD_SQUEEZE (1.9 cm) into the faces: the grip
            limit = 0.021 if any(n.endswith(("_hand", "_lower_arm")) for n in names) else 0.01
            assert c.dist > -limit, f"world {w}: {names} {c.dist:.3f}"
        # and the humanoid stands on (not in) the floor
        assert d.xpos[core.idx.body[0], 2].min() > 0.0


def test_mixed_init_through_gym_and_walk_frames_move():
    env = gym.make("CooHOI-Carry-v0", init="mixed", reference_prob=1.0)
    obs, _ = env.reset(seed=2)
    lay = env.unwrapped.obs_layout
    speeds = []
    for seed in range(8):
        obs, _ = env.reset(seed=seed)
        speeds.append(np.linalg.norm(obs[lay["body_vel"]][:3]))
    assert max(speeds) > 0.3  # clip velocities are carried into the start state
    default = gym.make("CooHOI-Carry-v0")
    obs, _ = default.reset(seed=2)
    assert np.linalg.norm(obs[lay["body_vel"]]) == 0.0


def test_cooperative_reference_starts_use_walk_frames_only():
    core = CarryCore(CarryConfig(init="reference", num_agents=2, object="long_box"), num_worlds=4, seed=0)
    core.reset()
    z = core._xpos[:, core.idx.object_body, 2]
    np.testing.assert_allclose(z, core.asset.rest_height * core.scale, atol=1e-6)


def test_unknown_motion_set_is_a_clear_error(tmp_path):
    with pytest.raises((ValueError, FileNotFoundError), match="nope"):
        CarryCore(CarryConfig(init="reference", motion_set=str(tmp_path / "nope.yaml")), num_worlds=1)
