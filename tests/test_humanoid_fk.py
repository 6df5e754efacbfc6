"""The MJCF humanoid matches SPEC §2, and poselib clips replay on it through MuJoCo FK."""

from pathlib import Path

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from coohoi_envs.humanoid import BODY_NAMES, DOF_NAMES, humanoid_model
from coohoi_envs.motions.importers import import_poselib, read_poselib
from coohoi_envs.motions.kinematics import forward_kinematics

POSELIB_DIR = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "poselib_motions"

# SPEC §2: (body, parent, offset from parent in the rest pose)
SPEC_TREE = [
    ("pelvis", None, None),
    ("torso", "pelvis", (0, 0, 0.236151)),
    ("head", "torso", (0, 0, 0.223894)),
    ("right_upper_arm", "torso", (-0.02405, -0.18311, 0.2435)),
    ("right_lower_arm", "right_upper_arm", (0, 0, -0.274788)),
    ("right_hand", "right_lower_arm", (0, 0, -0.258947)),
    ("left_upper_arm", "torso", (-0.02405, 0.18311, 0.2435)),
    ("left_lower_arm", "left_upper_arm", (0, 0, -0.274788)),
    ("left_hand", "left_lower_arm", (0, 0, -0.258947)),
    ("right_thigh", "pelvis", (0, -0.084887, 0)),
    ("right_shin", "right_thigh", (0, 0, -0.421546)),
    ("right_foot", "right_shin", (0, 0, -0.40987)),
    ("left_thigh", "pelvis", (0, 0.084887, 0)),
    ("left_shin", "left_thigh", (0, 0, -0.421546)),
    ("left_foot", "left_shin", (0, 0, -0.40987)),
]


def test_body_tree_matches_spec():
    m = humanoid_model()
    names = [m.body(i).name for i in range(1, m.nbody)]
    assert names == [b for b, _, _ in SPEC_TREE] == list(BODY_NAMES)
    for body, parent, offset in SPEC_TREE[1:]:
        b = m.body(body)
        assert m.body(b.parentid[0]).name == parent, body
        np.testing.assert_allclose(b.pos, offset, atol=1e-9, err_msg=body)
        np.testing.assert_allclose(b.quat, [1, 0, 0, 0], atol=1e-12, err_msg=body)
    # 28 hinges after the free root, in SPEC order, with the XYZ axes of a 3-hinge joint.
    assert m.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE and m.njnt == 29
    assert [m.joint(i).name for i in range(1, m.njnt)] == list(DOF_NAMES)
    for i, n in enumerate(DOF_NAMES, start=1):
        axis = {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1)}[n[-1]] if n[-2] == "_" and n[-1] in "xyz" else (0, 1, 0)
        np.testing.assert_allclose(m.jnt_axis[i], axis, err_msg=n)


def _poselib_global_positions(path: Path) -> np.ndarray:
    """Plain FK of a poselib clip from its own skeleton offsets and local rotations, (T, 15, 3)."""
    d = read_poselib(path)
    rot = np.asarray(d["rotation"]["arr"], dtype=np.float64)
    root = np.asarray(d["root_translation"]["arr"], dtype=np.float64)
    tree = d["skeleton_tree"]
    off = np.asarray(tree["local_translation"]["arr"], dtype=np.float64)
    parents = np.asarray(tree["parent_indices"]["arr"])
    names = list(tree["node_names"])
    glob, pos = [None] * len(names), np.zeros((rot.shape[0], len(names), 3))
    for j, p in enumerate(parents):
        r = Rotation.from_quat(rot[:, j])  # xyzw
        if p < 0:
            glob[j], pos[:, j] = r, root
        else:
            glob[j] = glob[p] * r
            pos[:, j] = pos[:, p] + glob[p].apply(off[j])
    return pos[:, [names.index(b) for b in BODY_NAMES]]


def test_poselib_walk_replays_through_mujoco_fk():
    path = POSELIB_DIR / "amp_humanoid_walk.npy"
    if not path.exists():
        pytest.skip(f"real poselib clip not available at {path}")
    clip = import_poselib(path, fps=None, height_fix=False)  # frame for frame, no shift
    expected = _poselib_global_positions(path)
    got = forward_kinematics(clip.qpos()).body_pos
    err = np.linalg.norm(got - expected, axis=-1)  # (T, 15)
    ends = [BODY_NAMES.index(b) for b in ("right_hand", "left_hand", "right_foot", "left_foot")]
    assert err[:, ends].max() < 0.01, f"hand/foot FK error {err[:, ends].max():.4f} m"
    assert err.max() < 0.01
