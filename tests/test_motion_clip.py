"""MotionClip: .npz round trip, deterministic bytes, validation naming the problem."""

import numpy as np
import pytest

from coohoi_envs.motions import MotionClip


def _clip(t=10, **kw):
    rng = np.random.default_rng(0)
    args = dict(fps=30.0, root_pos=rng.normal(size=(t, 3)), root_quat=np.tile([1.0, 0, 0, 0], (t, 1)),
                dof_pos=rng.normal(size=(t, 28)) * 0.1, name="c", source="test", tags=("walk",))
    args.update(kw)
    return MotionClip(**args)


def test_roundtrip_and_deterministic_bytes(tmp_path):
    c = _clip(object_pos=np.zeros((10, 3)), object_quat=np.tile([1.0, 0, 0, 0], (10, 1)), object_size=[0.5, 0.5, 0.5])
    a, b = c.save(tmp_path / "a.npz"), c.save(tmp_path / "b.npz")
    assert a.read_bytes() == b.read_bytes()
    d = MotionClip.load(a)
    for k in ("root_pos", "root_quat", "dof_pos", "object_pos", "object_quat", "object_size"):
        np.testing.assert_array_equal(getattr(d, k), getattr(c, k))
    assert (d.fps, d.name, d.source, d.tags) == (30.0, "c", "test", ("walk",))
    assert MotionClip.load(_clip(tags=()).save(tmp_path / "c.npz")).tags == ()


@pytest.mark.parametrize("kw, field", [
    (dict(dof_pos=np.zeros((10, 27))), "dof_pos"),
    (dict(root_pos=np.zeros((10, 2))), "root_pos"),
    (dict(root_quat=np.tile([2.0, 0, 0, 0], (10, 1))), "root_quat"),
    (dict(fps=0.0), "fps"),
    (dict(fps=-30.0), "fps"),
    (dict(object_pos=np.zeros((10, 3))), "object_quat"),
])
def test_validation_names_problem(kw, field):
    with pytest.raises(ValueError, match=field):
        _clip(**kw)


def test_nonfinite_named():
    dof = np.zeros((10, 28))
    dof[3, 5] = np.nan
    with pytest.raises(ValueError, match=r"dof_pos has a non-finite value at index \(3, 5\)"):
        _clip(dof_pos=dof)


def test_load_rejects_bad_files(tmp_path):
    arrays = _clip().to_arrays()
    del arrays["dof_pos"]
    np.savez(tmp_path / "missing.npz", **arrays)
    with pytest.raises(ValueError, match="dof_pos"):
        MotionClip.load(tmp_path / "missing.npz")
    arrays = _clip().to_arrays()
    arrays["root_quat"] = arrays["root_quat"] * 1.1
    np.savez(tmp_path / "quat.npz", **arrays)
    with pytest.raises(ValueError, match="root_quat.*unit quaternion"):
        MotionClip.load(tmp_path / "quat.npz")
    arrays = _clip().to_arrays()
    arrays["name"] = np.array([{"x": 1}], dtype=object)  # needs pickle: must not be loaded
    np.savez(tmp_path / "pickled.npz", **arrays)
    with pytest.raises(ValueError):
        MotionClip.load(tmp_path / "pickled.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="junk"):
        MotionClip.load(tmp_path / "junk.npz")


def test_time_reversal_and_resampling():
    t = np.arange(61) / 60.0
    root = np.stack((t, 2 * t, np.ones_like(t)), 1)
    yaw = 0.5 * t
    quat = np.stack((np.cos(yaw / 2), 0 * t, 0 * t, np.sin(yaw / 2)), 1)
    dof = np.tile(t[:, None], (1, 28))
    c = MotionClip(fps=60, root_pos=root, root_quat=quat, dof_pos=dof)
    r = c.time_reversed()
    np.testing.assert_array_equal(r.root_pos, root[::-1])
    s = c.resampled(30)
    assert s.num_frames == 31 and s.fps == 30 and s.duration == pytest.approx(c.duration)
    np.testing.assert_allclose(s.root_pos, root[::2], atol=1e-12)
    np.testing.assert_allclose(s.dof_pos, dof[::2], atol=1e-12)
    np.testing.assert_allclose(np.abs(np.sum(s.root_quat * quat[::2], 1)), 1, atol=1e-12)
