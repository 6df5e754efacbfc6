"""What users rely on and nothing else tested (issue 17 part 7): video outputs, the render and
motions commands, ``--resume`` semantics, and the env kwargs' effects."""

import math

import imageio.v2 as imageio
import numpy as np
import pytest

from coohoi_envs.terms import reference_terms
from coohoi_envs import cli
from coohoi_envs.config import CarryConfig
from coohoi_envs.core import CarryCore
from coohoi_envs.motions import DEFAULT_MOTION_SET, load_motion_set
from coohoi_envs.terms.observations import HUMANOID_STATE_DIM, TASK_DIM
from coohoi_envs.rotations import quat_to_mat


def _yaw_of_quat(q):
    m = quat_to_mat(np.asarray(q, float))
    return np.arctan2(m[..., 1, 0], m[..., 0, 0])


# ---------------------------------------------------------------- videos and images
def test_demo_writes_a_playable_mp4(tmp_path):
    from coohoi_envs.demo import run_demo

    out = tmp_path / "demo.mp4"
    r = run_demo(str(out), seconds=0.3, width=64, height=48)
    frames = imageio.mimread(out, memtest=False)  # decoded back through ffmpeg
    assert len(frames) == r["frames"] == 10 and frames[0].shape == (48, 64, 3)
    assert np.std(frames[-1]) > 5


def test_render_frame_command_writes_the_png(tmp_path, capsys):
    out = tmp_path / "frame.png"
    assert cli.main(["render", "frame", "--out", str(out), "--width", "64", "--height", "48", "--seed", "1"]) == 0
    img = imageio.imread(out)
    assert img.shape[:2] == (48, 64) and img.dtype == np.uint8 and img[..., :3].std() > 5
    assert f"wrote {out}" in capsys.readouterr().out


def test_motions_view_command_writes_the_clip_video(tmp_path, capsys):
    from coohoi_envs.motions import MotionClip

    clip = MotionClip.load(next(e.path for e in load_motion_set(DEFAULT_MOTION_SET)))
    src = clip.segment(0.0, 0.2).save(tmp_path / "short.npz")  # 6 frames at 30 fps
    n = MotionClip.load(src).num_frames
    out = tmp_path / "clip.mp4"
    assert cli.main(["motions", "view", str(src), "--out", str(out), "--width", "64", "--height", "48"]) == 0
    frames = imageio.mimread(out, memtest=False)
    assert len(frames) == n == 6 and frames[0].shape == (48, 64, 3) and np.std(frames[0]) > 5
    assert f"({n} frames)" in capsys.readouterr().out


# ---------------------------------------------------------------- env kwargs
def _core(**kw):
    core = CarryCore(CarryConfig(**kw), num_worlds=4, seed=3)
    core.reset()
    return core


def test_actions_beyond_one_are_clipped_to_the_bounds():
    rng = np.random.default_rng(0)
    a = rng.uniform(-1, 1, (4, 1, 28))
    a[np.abs(a) > 0.5] *= 4.0  # well outside [-1, 1], on both sides
    assert np.abs(a).max() > 1.5
    big, clipped = _core(), _core()
    for _ in range(3):
        rb, rc = big.step(a), clipped.step(np.clip(a, -1.0, 1.0))
        np.testing.assert_array_equal(rb.obs, rc.obs)
    np.testing.assert_array_equal(big._ctrl, clipped._ctrl)
    inside = _core()
    inside.step(a * 0.5 / np.abs(a).max())  # a different, in-range action moves differently
    assert not np.array_equal(inside._ctrl, big._ctrl)


def test_yaw_ranges_set_object_agent_and_target_headings():
    core = _core(object_yaw=(0.5, 0.5), agent_yaw=(-1.0, -1.0), target_yaw=(2.0, 2.0))
    ix = core.idx
    np.testing.assert_allclose(_yaw_of_quat(core._xquat[:, ix.object_body]), 0.5, atol=1e-6)
    np.testing.assert_allclose(_yaw_of_quat(core._xquat[:, ix.body[0, 0]]), -1.0, atol=1e-6)
    np.testing.assert_allclose(_yaw_of_quat(core.target_quat), 2.0, atol=1e-6)
    wide = _core(object_yaw=(-1.0, 1.0))
    yaw = _yaw_of_quat(wide._xquat[:, ix.object_body])
    assert np.all(np.abs(yaw) <= 1.0 + 1e-9) and np.ptp(yaw) > 0.1  # drawn inside the range


def test_stand_offset_moves_the_stand_point_off_the_handle_face():
    near, far = _core(stand_offset=0.2, object_yaw=(0.0, 0.0)), _core(stand_offset=0.7, object_yaw=(0.0, 0.0))
    lay = near.obs_layout["stand_point"]
    kn, kf = reference_terms.kinematics(near, slice(None)), reference_terms.kinematics(far, slice(None))
    sn, sf = kn.handle[3], kf.handle[3]  # world stand points, (B, A, 3)
    np.testing.assert_allclose(np.linalg.norm((sf - sn)[..., :2], axis=-1), 0.5, atol=1e-9)
    # farther from the object's centre by the difference, and the observation shows it
    dn = np.linalg.norm((sn - kn.obj_pos[:, None])[..., :2], axis=-1)
    df = np.linalg.norm((sf - kf.obj_pos[:, None])[..., :2], axis=-1)
    np.testing.assert_allclose(df - dn, 0.5, atol=1e-9)
    assert not np.allclose(near.compute().obs[..., lay], far.compute().obs[..., lay])


def test_place_radius_decides_when_the_held_reward_is_full():
    kw = dict(target_distance=(0.3, 0.3), agent_distance=(6.0, 6.0))
    tight, loose = _core(place_radius=0.2, **kw), _core(place_radius=0.4, **kw)
    held_tight, held_loose = tight.compute().terms["reward_held"], loose.compute().terms["reward_held"]
    assert np.all(held_tight < 0.5)  # hands 6 m from the box, not placed
    np.testing.assert_array_equal(held_loose, 1.0)  # resting 0.3 m from the target: placed


def test_success_radius_and_info_success_in_the_gym_env():
    import gymnasium as gym

    env = gym.make("CooHOI-Carry-v0", target_distance=(0.0, 0.0), agent_distance=(6.0, 6.0))
    _, info = env.reset(seed=0)
    *_, info = env.step(np.zeros(28, np.float32))
    assert info["success"] is True and info["distance_to_target"] < 0.01
    env = gym.make("CooHOI-Carry-v0", target_distance=(0.5, 0.5), agent_distance=(6.0, 6.0), success_radius=0.6)
    env.reset(seed=0)
    *_, info = env.step(np.zeros(28, np.float32))
    assert info["success"] is True and info["distance_to_target"] == pytest.approx(0.5, abs=0.01)
    env = gym.make("CooHOI-Carry-v0", target_distance=(0.5, 0.5), agent_distance=(6.0, 6.0))  # 0.2 m default
    env.reset(seed=0)
    *_, info = env.step(np.zeros(28, np.float32))
    assert info["success"] is False


def test_observe_mass_appends_each_worlds_mass():
    core = _core(observe_mass=True, mass=(2.0, 13.0))
    obs = core.compute().obs
    assert obs.shape[-1] == HUMANOID_STATE_DIM + TASK_DIM + 1 == core.obs_dim
    np.testing.assert_allclose(obs[:, 0, -1], core.mass, rtol=1e-6)  # kg, world by world
    assert np.ptp(core.mass) > 0.5 and np.all((core.mass >= 2.0) & (core.mass <= 13.0))
    np.testing.assert_allclose(core.batch.expanded("body_mass")[:, core.idx.object_body], core.mass)
    assert _core().obs_dim == HUMANOID_STATE_DIM + TASK_DIM  # off by default


def test_user_mesh_object_inside_the_env(tmp_path):
    import trimesh

    from coohoi_envs.objects import load_mesh_object

    path = tmp_path / "crate.obj"
    trimesh.creation.box(extents=(0.5, 0.4, 0.3)).export(path)
    asset = load_mesh_object(path, mass=6.0)
    core = CarryCore(CarryConfig(object=asset, size_scale=(1.0, 1.0), mass=(6.0, 6.0)), num_worlds=2, seed=0)
    core.reset()
    ob = core.idx.object_body
    assert any(core.model.geom_type[g] == 7 for g in core.idx.object_geoms)  # mjGEOM_MESH
    np.testing.assert_allclose(core._xpos[:, ob, 2], 0.15, atol=1e-3)  # resting on its 0.3 m height
    np.testing.assert_allclose(core.batch.expanded("body_mass")[:, ob], 6.0)
    for _ in range(10):
        res = core.step(np.zeros((2, 1, 28)))
    assert np.isfinite(res.obs).all() and not (res.reason == 3).any()
    np.testing.assert_allclose(core._xpos[:, ob, 2], 0.15, atol=5e-3)  # still resting, not sinking
    lay = core.obs_layout["handle_bbox"]
    corners = res.obs[:, 0, lay].reshape(2, 8, 3)
    span = np.linalg.norm(corners[:, :, None] - corners[:, None], axis=-1).max(axis=(1, 2))
    assert np.all(span > 0.0) and np.all(span <= np.linalg.norm([0.5, 0.4, 0.3]) + 1e-4)  # a part of the crate


# ---------------------------------------------------------------- training and evaluation commands
@pytest.fixture(scope="module")
def tiny_amp_run(tmp_path_factory):
    pytest.importorskip("torch")
    pytest.importorskip("torchrl")
    out = tmp_path_factory.mktemp("amp_cli") / "run"
    assert cli.main(["train", "amp", "--preset", "tiny", "--num-envs", "4", "--total-frames", "32", "--out",
                     str(out), "--seed", "1", "--no-progress", "--env-set", "max_episode_steps=5"]) == 0
    return out


def test_evaluate_video_writes_an_mp4_of_two_episodes(tiny_amp_run, tmp_path):
    video = tmp_path / "eval.mp4"
    assert cli.main(["evaluate", str(tiny_amp_run), "--episodes", "2", "--seeds", "1", "--device", "cpu",
                     "--video", str(video), "--out", str(tmp_path / "eval")]) == 0
    frames = imageio.mimread(video, memtest=False)
    # two 5-step episodes of world 0: the first frame, then one per step
    assert len(frames) == 11 and frames[0].ndim == 3 and np.std(frames[0]) > 5
    assert (tmp_path / "eval.md").exists()


def test_resume_takes_the_stored_config_and_extends_total_frames(tiny_amp_run, tmp_path, capsys):
    import shutil

    import torch

    run = tmp_path / "run"
    shutil.copytree(tiny_amp_run, run)
    before = torch.load(run / "checkpoint.pt", weights_only=True)
    assert before["frames"] == 32 and before["iteration"] == 1
    # a different preset and world count on the command line: the run's own win; --env-set (and
    # --set) change the stored config's fields (tests/test_resume_changes.py)
    assert cli.main(["train", "amp", "--preset", "cpu", "--num-envs", "64", "--total-frames", "96", "--out",
                     str(run), "--resume", "--no-progress", "--env-set", "max_episode_steps=600"]) == 0
    assert f"resuming {run / 'checkpoint.pt'} with max_episode_steps=600" in capsys.readouterr().out
    after = torch.load(run / "checkpoint.pt", weights_only=True)
    assert after["frames"] == 96 and after["iteration"] == 3  # extended from 32 to 96 frames
    cfg, old = after["config"], before["config"]
    assert cfg["total_frames"] == 96
    changed = ("total_frames", "env_kwargs")
    assert {k: v for k, v in cfg.items() if k not in changed} == {k: v for k, v in old.items() if k not in changed}
    assert cfg["num_envs"] == 4 and cfg["env_kwargs"] == {**old["env_kwargs"], "max_episode_steps": 600}
    import csv

    rows = list(csv.DictReader(open(run / "metrics.csv")))
    assert [int(r["iteration"]) for r in rows] == [1, 2, 3]
    # resuming without --total-frames keeps the stored budget: nothing left to train
    assert cli.main(["train", "amp", "--out", str(run), "--resume", "--no-progress"]) == 0
    assert torch.load(run / "checkpoint.pt", weights_only=True)["iteration"] == 3


def test_stand_point_and_yaw_are_ranges_checked():
    for bad in (dict(object_yaw=(1.0, 0.0)), dict(stand_offset=-0.1), dict(success_radius=math.inf),
                dict(held_sharpness=0.0), dict(held_sharpness=math.nan), dict(carry_speed_weight=-0.1),
                dict(put_weight=math.inf), dict(face_done_near="yes"), dict(use_stand_point=1)):
        with pytest.raises(ValueError, match=next(iter(bad))):
            CarryConfig(**bad)
