"""MotionLibrary: weighted sampling, interpolation, AMP features equal to the simulator's."""

import mujoco
import numpy as np
import pytest

from coohoi_envs.humanoid import KEY_BODY_INDEX, humanoid_model
from coohoi_envs.motions import DEFAULT_MOTION_SET, MotionClip, MotionLibrary, load_motion_set, place_states
from coohoi_envs.motions.kinematics import body_ids
from coohoi_envs.terms.observations import amp_features
from coohoi_envs.rotations import quat_rotate, yaw_of


@pytest.fixture(scope="module")
def lib():
    return MotionLibrary.from_file(DEFAULT_MOTION_SET)


def test_motion_set_and_weights(lib):
    entries = load_motion_set(DEFAULT_MOTION_SET)
    assert lib.num_clips == len(entries) >= 12
    w = np.array([e.weight for e in entries])
    np.testing.assert_allclose(lib.weights, w / w.sum())
    ids = lib.sample_clips(200_000, np.random.default_rng(0))
    np.testing.assert_allclose(np.bincount(ids, minlength=lib.num_clips) / len(ids), lib.weights, atol=0.005)
    ids, t = lib.sample(10_000, np.random.default_rng(1))
    assert np.all(t >= 0) and np.all(t <= lib.durations[ids])


def test_bad_motion_set(tmp_path):
    (tmp_path / "a.yaml").write_text("motions:\n  - file: nope.npz\n")
    with pytest.raises(ValueError, match="nope.npz"):
        load_motion_set(tmp_path / "a.yaml")
    (tmp_path / "b.yaml").write_text(f"motions:\n  - file: {DEFAULT_MOTION_SET.parent / 'walk_forward.npz'}\n    weight: -1\n")
    with pytest.raises(ValueError, match="weight"):
        load_motion_set(tmp_path / "b.yaml")
    (tmp_path / "c.json").write_text('{"clips": []}')
    with pytest.raises(ValueError, match="motions"):
        load_motion_set(tmp_path / "c.json")


def test_amp_features_match_simulator(lib):
    """Set MuJoCo to library frames; features from the sim equal the library's within 1e-5."""
    m = humanoid_model()
    d = mujoco.MjData(m)
    rng = np.random.default_rng(2)
    ids = rng.integers(0, lib.num_clips, 20)
    frames = np.array([rng.integers(0, lib.num_frames[c]) for c in ids])
    times = frames / lib.fps[ids]
    s = lib.sample_states(len(ids), rng, clip_ids=ids, times=times)
    lib_feat = lib.amp_features(ids, times)
    keys = body_ids()[list(KEY_BODY_INDEX)]
    for i in range(len(ids)):
        d.qpos[:], d.qvel[:] = s["qpos"][i], s["qvel"][i]
        mujoco.mj_forward(m, d)
        sim = amp_features(d.qpos[0:3], d.qpos[3:7], d.qvel[0:3], quat_rotate(d.xquat[1], d.qvel[3:6]),
                           d.qpos[7:], d.qvel[6:], d.xpos[keys])
        np.testing.assert_allclose(sim, lib_feat[i], atol=1e-5)
        np.testing.assert_allclose(d.xpos[body_ids()], s["body_pos"][i], atol=1e-9)
        # Body velocities from the library equal MuJoCo's for that qvel (object_velocity at origin).
        v = np.zeros(6)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, keys[0], v, 0)
        np.testing.assert_allclose(v[3:], s["body_vel"][i, KEY_BODY_INDEX[0]], atol=1e-9)
        np.testing.assert_allclose(v[:3], s["body_ang_vel"][i, KEY_BODY_INDEX[0]], atol=1e-9)


def test_interpolation_and_stacking(lib):
    c = lib.clip_names.index("walk_forward")
    clip = lib.clips[c]
    t = np.array([10.5 / clip.fps])
    s = lib.state(np.array([c]), t)
    np.testing.assert_allclose(s["dof_pos"][0], 0.5 * (clip.dof_pos[10] + clip.dof_pos[11]), atol=1e-12)
    np.testing.assert_allclose(s["root_pos"][0], 0.5 * (clip.root_pos[10] + clip.root_pos[11]), atol=1e-12)
    assert np.linalg.norm(s["root_quat"][0]) == pytest.approx(1.0)
    obs = lib.amp_obs(np.array([c]), t, num_steps=3)
    assert obs.shape == (1, 315)
    np.testing.assert_allclose(obs[0, 105:210], lib.amp_features(np.array([c]), t + lib.dt)[0])
    # Exact frame times reproduce the precomputed per-frame features.
    g = lib.frame_offset[c] + 7
    np.testing.assert_allclose(lib.amp_features(np.array([c]), np.array([7 / clip.fps]))[0], lib.frame_amp[g], atol=1e-12)


def test_velocity_finite_differences(lib):
    """Body velocities (MuJoCo from finite-difference qvel) agree with differentiated FK positions."""
    c = lib.clip_names.index("walk_forward")
    o, n = lib.frame_offset[c], lib.num_frames[c]
    pos = lib.body_pos[o : o + n]
    fd = np.gradient(pos, 1 / lib.fps[c], axis=0)
    err = np.linalg.norm(fd[2:-2] - lib.body_vel[o + 2 : o + n - 2], axis=-1)
    # Both are central-difference approximations; they differ most on fast swing limbs.
    rel = err / (np.linalg.norm(fd[2:-2], axis=-1) + 0.5)
    assert np.median(err) < 0.01 and rel.max() < 0.15, (np.median(err), rel.max())


def test_sample_amp_obs_is_the_seeded_batch_of_amp_obs(lib):
    """Demo sampling draws (clip, time) like ``sample`` and returns exactly ``amp_obs`` of them,
    frames inside each clip (its cost is a benchmark: benchmarks/amp_separability.py --sampling)."""
    obs = lib.sample_amp_obs(4096, np.random.default_rng(3))
    assert obs.shape == (4096, 2 * 105) and np.all(np.isfinite(obs))
    ids, t = lib.sample(4096, np.random.default_rng(3), end_margin=lib.dt)
    np.testing.assert_array_equal(obs, lib.amp_obs(ids, t))
    assert np.all(t + lib.dt <= lib.durations[ids] + 1e-12)  # the second frame is still in the clip


def test_hoi_reference_states_and_placement(lib):
    c = lib.clip_names.index("carry_forward")
    rng = np.random.default_rng(4)
    s = lib.sample_states(64, rng, clip_ids=np.full(64, c))
    assert s["has_object"].all() and s["qpos"].shape == (64, 35) and s["qvel"].shape == (64, 34)
    np.testing.assert_allclose(s["object_size"], 0.5)
    hands = s["body_pos"][:, [5, 8]]
    np.testing.assert_allclose(hands.mean(1)[:, :2], s["object_pos"][:, :2], atol=0.02)  # box between the hands
    walk = lib.sample_states(8, rng, clip_ids=np.zeros(8, int))
    assert not walk["has_object"].any()
    p = place_states(s, np.tile([3.0, -2.0], (64, 1)), np.full(64, 1.0))
    np.testing.assert_allclose(p["qpos"][:, :2], np.tile([3.0, -2.0], (64, 1)))
    np.testing.assert_allclose(yaw_of(p["qpos"][:, 3:7]), 1.0, atol=1e-9)
    rel0 = np.linalg.norm(s["object_pos"] - s["body_pos"][:, 5], axis=1)
    rel1 = np.linalg.norm(p["object_pos"] - p["body_pos"][:, 5], axis=1)
    np.testing.assert_allclose(rel0, rel1, atol=1e-9)
    np.testing.assert_allclose(p["qpos"][:, 2], s["qpos"][:, 2])


def test_library_from_clips_validates():
    clip = MotionClip(fps=30, root_pos=np.zeros((3, 3)), root_quat=np.tile([1.0, 0, 0, 0], (3, 1)), dof_pos=np.zeros((3, 28)))
    with pytest.raises(ValueError, match="weights"):
        MotionLibrary([clip], weights=[-1.0])
    with pytest.raises(ValueError, match="amp_obs_steps"):
        MotionLibrary([clip], amp_obs_steps=0)
    single = MotionLibrary([clip])
    assert single.sample_amp_obs(5, np.random.default_rng(0)).shape == (5, 210)
