"""Importers: poselib (restricted unpickler), AMASS SMPL-H/-X, BVH (CMU skeleton)."""

from collections import OrderedDict
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from coohoi_envs.humanoid import BODY_NAMES, DOF_NAMES, JOINTS
from coohoi_envs.motions import import_amass, import_bvh, import_poselib
from coohoi_envs.motions.importers import SMPL_BODY_JOINT, SMPL_FROM_OURS, SMPL_PARENTS, smpl_rest_alignment
from coohoi_envs.motions.kinematics import lowest_foot_height

POSELIB_DIR = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "poselib_motions"
DOF = {n: i for i, n in enumerate(DOF_NAMES)}
PARENT = {"pelvis": None, "torso": "pelvis", "head": "torso", "right_upper_arm": "torso",
          "right_lower_arm": "right_upper_arm", "right_hand": "right_lower_arm", "left_upper_arm": "torso",
          "left_lower_arm": "left_upper_arm", "left_hand": "left_lower_arm", "right_thigh": "pelvis",
          "right_shin": "right_thigh", "right_foot": "right_shin", "left_thigh": "pelvis",
          "left_shin": "left_thigh", "left_foot": "left_shin"}


@pytest.mark.parametrize("name", ["walk", "dance", "hop", "run"])
def test_real_poselib_clips(name):
    path = POSELIB_DIR / f"amp_humanoid_{name}.npy"
    if not path.exists():
        pytest.skip(f"real poselib clip not available at {path}")
    raw = import_poselib(path, fps=None, height_fix=False)
    clip = import_poselib(path)
    assert raw.fps == 60 and clip.fps == 30
    assert clip.duration == pytest.approx(raw.duration, abs=1 / 30)
    assert np.all(np.isfinite(clip.dof_pos))
    assert lowest_foot_height(clip.qpos()).min() == pytest.approx(0.0, abs=1e-9)  # height fix


def test_poselib_refuses_code(tmp_path):
    marker = tmp_path / "pwned"

    class Evil:
        def __reduce__(self):
            import os
            return (os.system, (f"touch {marker}",))

    path = tmp_path / "evil.npy"
    np.save(path, np.array(OrderedDict(rotation=Evil()), dtype=object), allow_pickle=True)
    with pytest.raises(ValueError, match="refusing to unpickle global (posix|os).system"):
        import_poselib(path)
    assert not marker.exists()
    np.save(tmp_path / "plain.npy", np.zeros(3))
    with pytest.raises(ValueError, match="object array"):
        import_poselib(tmp_path / "plain.npy")


def _our_global_rotations(dof: np.ndarray, root: Rotation) -> dict:
    local = {"pelvis": root}
    for (name, body, k), start in zip(JOINTS, np.cumsum([0] + [j[2] for j in JOINTS[:-1]])):
        a = dof[:, start : start + k]
        local[body] = Rotation.from_euler("XYZ", a) if k == 3 else Rotation.from_rotvec(np.pad(a, ((0, 0), (1, 1))))
    glob = {}
    for b in BODY_NAMES:
        glob[b] = local.get(b, Rotation.identity(len(dof))) if PARENT[b] is None else glob[PARENT[b]] * local.get(b, Rotation.identity(len(dof)))
    return glob


def _known_motion(t=12, seed=0):
    rng = np.random.default_rng(seed)
    dof = rng.uniform(-0.5, 0.5, size=(t, 28))
    for n in ("right_knee", "left_knee"):
        dof[:, DOF[n]] = rng.uniform(0.1, 1.5, t)
    for n in ("right_elbow", "left_elbow"):
        dof[:, DOF[n]] = rng.uniform(-1.5, -0.1, t)
    root = Rotation.from_euler("ZYX", np.stack((rng.uniform(-3, 3, t), rng.uniform(-.3, .3, t), rng.uniform(-.3, .3, t)), 1))
    return dof, root


@pytest.mark.parametrize("n_joints, rate_key", [(52, "mocap_framerate"), (55, "mocap_frame_rate")])
def test_amass_known_rotations(tmp_path, n_joints, rate_key):
    t = 12
    dof, root = _known_motion(t)
    ours = _our_global_rotations(dof, root)
    c = Rotation.from_matrix(SMPL_FROM_OURS)
    g = [None] * 22
    split = Rotation.from_euler("xyz", [0.2, -0.1, 0.3])  # part of the abdomen goes into spine1
    for j, p in enumerate(SMPL_PARENTS):
        body = next((b for b, jj in SMPL_BODY_JOINT.items() if jj == j), None)
        if body is not None:
            g[j] = ours[body] * smpl_rest_alignment(body).inv() * c.inv()
        else:
            g[j] = g[p] * split if j == 3 else g[p]
    poses = np.zeros((t, 3 * n_joints))
    for j, p in enumerate(SMPL_PARENTS):
        poses[:, 3 * j : 3 * j + 3] = (g[j] if p < 0 else g[p].inv() * g[j]).as_rotvec()
    trans = np.cumsum(np.full((t, 3), 0.01), 0) + [0, 0, 0.9]
    path = tmp_path / "amass.npz"
    np.savez(path, poses=poses, trans=trans, betas=np.zeros(16), gender=np.array("neutral"), **{rate_key: np.array(60.0)})
    clip = import_amass(path, fps=None, height_fix=False)
    assert clip.fps == 60 and clip.source.startswith("amass:SMPL-" + ("H" if n_joints == 52 else "X"))
    np.testing.assert_allclose(clip.dof_pos, dof, atol=1e-9)
    np.testing.assert_allclose(np.abs(np.sum(clip.root_quat * root.as_quat(scalar_first=True), 1)), 1, atol=1e-9)
    np.testing.assert_allclose(clip.root_pos, trans)
    assert import_amass(path).fps == 30


def test_amass_semantics(tmp_path):
    """Standing SMPL (root_orient Rx(90°) in AMASS's z-up world): flexions map to our hinges."""
    poses = np.zeros((2, 156))
    poses[:, 0:3] = [np.pi / 2, 0, 0]
    poses[:, 3 * 18 : 3 * 18 + 3] = [0, -1.0, 0]  # left elbow flexes forward (about SMPL y)
    poses[:, 3 * 4 : 3 * 4 + 3] = [0.8, 0, 0]  # left knee flexes (about SMPL x)
    np.savez(tmp_path / "s.npz", poses=poses, trans=np.zeros((2, 3)), mocap_framerate=np.array(30.0))
    clip = import_amass(tmp_path / "s.npz", fps=None)
    up = Rotation.from_quat(clip.root_quat[0], scalar_first=True).apply([0, 0, 1])
    np.testing.assert_allclose(up, [0, 0, 1], atol=1e-9)
    assert clip.dof_pos[0, DOF["left_elbow"]] == pytest.approx(-1.0)
    assert clip.dof_pos[0, DOF["left_knee"]] == pytest.approx(0.8)
    # SMPL's zero pose is a T-pose: our arms (rest: down) come out abducted by 90°.
    np.testing.assert_allclose(clip.dof_pos[0, [DOF["right_shoulder_x"], DOF["left_shoulder_x"]]],
                               [-np.pi / 2, np.pi / 2], atol=1e-9)
    with pytest.raises(ValueError, match="trans"):
        np.savez(tmp_path / "bad.npz", poses=poses, mocap_framerate=np.array(30.0))
        import_amass(tmp_path / "bad.npz")


CMU_BVH = """HIERARCHY
ROOT Hips
{{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT LeftUpLeg
  {{ OFFSET {s1} 0 0
    CHANNELS 3 Zrotation Yrotation Xrotation
    JOINT LeftLeg
    {{ OFFSET 0 -{l1} 0
      CHANNELS 3 Zrotation Yrotation Xrotation
      JOINT LeftFoot
      {{ OFFSET 0 -{l2} 0
        CHANNELS 3 Zrotation Yrotation Xrotation
        End Site
        {{ OFFSET 0 0 {f} }}
      }}
    }}
  }}
  JOINT RightUpLeg
  {{ OFFSET -{s1} 0 0
    CHANNELS 3 Zrotation Yrotation Xrotation
    JOINT RightLeg
    {{ OFFSET 0 -{l1} 0
      CHANNELS 3 Zrotation Yrotation Xrotation
      JOINT RightFoot
      {{ OFFSET 0 -{l2} 0
        CHANNELS 3 Zrotation Yrotation Xrotation
        End Site
        {{ OFFSET 0 0 {f} }}
      }}
    }}
  }}
  JOINT Spine1
  {{ OFFSET 0 {sp} 0
    CHANNELS 3 Zrotation Yrotation Xrotation
    JOINT Head
    {{ OFFSET 0 {sp} 0
      CHANNELS 3 Zrotation Yrotation Xrotation
      End Site
      {{ OFFSET 0 {sp} 0 }}
    }}
    JOINT LeftArm
    {{ OFFSET {sh} {sp} 0
      CHANNELS 3 Zrotation Yrotation Xrotation
      JOINT LeftForeArm
      {{ OFFSET {a} 0 0
        CHANNELS 3 Zrotation Yrotation Xrotation
        JOINT LeftHand
        {{ OFFSET {a} 0 0
          CHANNELS 3 Zrotation Yrotation Xrotation
          End Site
          {{ OFFSET {f} 0 0 }}
        }}
      }}
    }}
    JOINT RightArm
    {{ OFFSET -{sh} {sp} 0
      CHANNELS 3 Zrotation Yrotation Xrotation
      JOINT RightForeArm
      {{ OFFSET -{a} 0 0
        CHANNELS 3 Zrotation Yrotation Xrotation
        JOINT RightHand
        {{ OFFSET -{a} 0 0
          CHANNELS 3 Zrotation Yrotation Xrotation
          End Site
          {{ OFFSET -{f} 0 0 }}
        }}
      }}
    }}
  }}
}}
MOTION
Frames: {n}
Frame Time: 0.0083333333
{motion}
"""
BVH_JOINTS = ["Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "RightUpLeg", "RightLeg", "RightFoot", "Spine1",
              "Head", "LeftArm", "LeftForeArm", "LeftHand", "RightArm", "RightForeArm", "RightHand"]


def test_bvh_known_pose(tmp_path):
    """A y-up T-pose CMU-named skeleton in centimetres (2× our leg length)."""
    frames = []
    for k in range(3):
        rot = {j: (0.0, 0.0, 0.0) for j in BVH_JOINTS}  # (Z, Y, X) degrees
        rot["Hips"] = (0.0, 45.0 * k, 0.0)  # yaw about the file's up axis
        rot["LeftForeArm"] = (0.0, -30.0 * k, 0.0)  # flexes forward (about y of a +x arm)
        rot["RightLeg"] = (0.0, 0.0, 30.0 * k)  # knee flexion (about x)
        root = [10.0 * k, 200.0, 0.0]
        frames.append(" ".join(f"{v:.6f}" for v in root + [c for j in BVH_JOINTS for c in rot[j]]))
    text = CMU_BVH.format(s1=17, l1=84.3092, l2=81.974, f=10, sp=25, sh=18, a=26, n=3, motion="\n".join(frames))
    path = tmp_path / "cmu.bvh"
    path.write_text(text)
    clip = import_bvh(path, fps=None, height_fix=False)
    assert clip.fps == pytest.approx(120.0)
    d = clip.dof_pos
    # T-pose rest → our arms (rest: down) are abducted 90°.
    assert d[0, DOF["right_shoulder_x"]] == pytest.approx(-np.pi / 2)
    assert d[0, DOF["left_shoulder_x"]] == pytest.approx(np.pi / 2)
    np.testing.assert_allclose(d[:, DOF["left_elbow"]], np.radians([0, -30, -60]), atol=1e-9)
    np.testing.assert_allclose(d[:, DOF["right_knee"]], np.radians([0, 30, 60]), atol=1e-9)
    others = [i for i, n in enumerate(DOF_NAMES) if n not in ("right_shoulder_x", "left_shoulder_x", "left_elbow", "right_knee")]
    np.testing.assert_allclose(d[:, others], 0, atol=1e-9)
    yaw = Rotation.from_quat(clip.root_quat, scalar_first=True).as_euler("ZYX")[:, 0]
    np.testing.assert_allclose(yaw, np.radians([0, 45, 90]), atol=1e-9)
    # Units: file is 2× our size; the file's x (left) is our y, its z (forward) our x.
    np.testing.assert_allclose(clip.root_pos[:, 1], [0, 0.05, 0.10], atol=1e-6)
    np.testing.assert_allclose(clip.root_pos[:, 2], 1.0, atol=1e-6)
    assert import_bvh(path).fps == 30


def test_bvh_errors(tmp_path):
    (tmp_path / "a.bvh").write_text("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 1 Wrotation\n}\n")
    with pytest.raises(ValueError, match="Wrotation"):
        import_bvh(tmp_path / "a.bvh")
    (tmp_path / "b.bvh").write_text("HIERARCHY\nROOT Pelvis\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Yrotation Xrotation\n}\nMOTION\nFrames: 1\nFrame Time: 0.01\n0 0 0\n")
    with pytest.raises(ValueError, match="CMU naming"):
        import_bvh(tmp_path / "b.bvh")


ASSIMP_DIRS = [Path("/usr/share/assimp-testmodels"), Path("/usr/share/doc/assimp-testmodels")]


def test_assimp_cmu_bvh():
    files = [p for d in ASSIMP_DIRS if d.exists() for p in d.rglob("*.bvh")]
    if not files:
        pytest.skip("Debian assimp-testmodels (CMU BVH files) not installed")
    done = 0
    for f in files:
        try:
            clip = import_bvh(f)
        except ValueError as e:
            if "CMU naming" in str(e):
                continue  # not a CMU skeleton
            raise
        assert np.all(np.isfinite(clip.dof_pos)) and clip.fps == 30
        done += 1
    if not done:
        pytest.skip("no CMU-skeleton BVH among assimp-testmodels")
