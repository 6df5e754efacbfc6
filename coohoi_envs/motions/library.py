"""MotionLibrary: weighted clips, interpolated states, AMP features, reference states (SPEC §4, §7).

Everything per frame (qvel by finite differences, body poses and velocities by MuJoCo FK) is
precomputed once at load and stored flat over all clips, so sampling is pure numpy indexing and
interpolation with no per-sample Python loop.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
import yaml
from scipy.spatial.transform import Rotation

from ..humanoid import KEY_BODY_INDEX
from ..terms.observations import amp_features
from ..rotations import quat_from_yaw, quat_mul, quat_rotate, quat_slerp, yaw_of
from .clip import MotionClip
from .kinematics import finite_difference_qvel, forward_kinematics

AMP_FRAME_DIM = 105


@dataclass(frozen=True)
class MotionSetEntry:
    path: Path
    weight: float


def load_motion_set(path: str | Path) -> list[MotionSetEntry]:
    """Parse a YAML/JSON motion set: ``{"motions": [{"file": ..., "weight": ...}, ...]}``.

    Relative file paths resolve against the set file's folder; weight defaults to 1.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise ValueError(f"cannot read motion set {path}: {e}") from e
    data = json.loads(text) if path.suffix.lower() == ".json" else yaml.safe_load(text)
    if not isinstance(data, dict) or not isinstance(data.get("motions"), list) or not data["motions"]:
        raise ValueError(f"{path}: a motion set needs a non-empty 'motions' list")
    out = []
    for i, item in enumerate(data["motions"]):
        if isinstance(item, str):
            item = {"file": item}
        if not isinstance(item, dict) or "file" not in item:
            raise ValueError(f"{path}: motions[{i}] needs a 'file' field, got {item!r}")
        w = item.get("weight", 1.0)
        if not isinstance(w, (int, float)) or not np.isfinite(w) or w <= 0:
            raise ValueError(f"{path}: motions[{i}].weight must be a number > 0, got {w!r}")
        f = Path(item["file"])
        f = f if f.is_absolute() else path.parent / f
        if not f.exists():
            raise ValueError(f"{path}: motions[{i}].file {item['file']!r} does not exist ({f})")
        out.append(MotionSetEntry(f, float(w)))
    return out


def _lerp(a: np.ndarray, b: np.ndarray, w: np.ndarray) -> np.ndarray:
    w = w.reshape(w.shape + (1,) * (a.ndim - w.ndim))
    return a + (b - a) * w


class MotionLibrary:
    """Clips with sampling weights; (clip, time) → interpolated state, AMP features, sim state.

    Clip probability is its normalised weight; time is uniform over the clip's duration.
    ``dt`` is the spacing of stacked AMP frames (the control period, [1/30] s).
    """

    def __init__(self, clips: Sequence[MotionClip], weights: Sequence[float] | None = None,
                 amp_obs_steps: int = 2, dt: float = 1.0 / 30.0) -> None:
        if not clips:
            raise ValueError("MotionLibrary needs at least one clip")
        w = np.ones(len(clips)) if weights is None else np.asarray(weights, dtype=np.float64)
        if w.shape != (len(clips),) or not np.all(np.isfinite(w)) or np.any(w < 0) or w.sum() <= 0:
            raise ValueError(f"weights must be {len(clips)} finite numbers ≥ 0 with a positive sum, got {w}")
        if int(amp_obs_steps) < 1:
            raise ValueError(f"amp_obs_steps must be ≥ 1, got {amp_obs_steps}")
        if not dt > 0:
            raise ValueError(f"dt must be > 0, got {dt}")
        self.clips = list(clips)
        self.weights = w / w.sum()
        self.amp_obs_steps = int(amp_obs_steps)
        self.dt = float(dt)
        self._build()

    @classmethod
    def from_file(cls, path: str | Path, **kwargs) -> "MotionLibrary":
        """Load a motion-set file (YAML/JSON) or a single clip ``.npz``."""
        path = Path(path)
        if path.suffix.lower() == ".npz":
            return cls([MotionClip.load(path)], **kwargs)
        entries = load_motion_set(path)
        return cls([MotionClip.load(e.path) for e in entries], [e.weight for e in entries], **kwargs)

    # ---- precompute ---------------------------------------------------------------------------
    def _build(self) -> None:
        n = [c.num_frames for c in self.clips]
        self.num_frames = np.asarray(n)
        self.frame_offset = np.concatenate(([0], np.cumsum(n)[:-1]))
        self.fps = np.array([c.fps for c in self.clips])
        self.durations = np.array([c.duration for c in self.clips])
        self.clip_has_object = np.array([c.has_object for c in self.clips])
        self.object_size = np.array([c.object_size if c.object_size is not None else np.zeros(3)
                                     for c in self.clips])
        qpos, qvel, bp, bq, bv, bw, opos, oquat, ovel, oang = ([] for _ in range(10))
        for c in self.clips:
            q = c.qpos()
            v = finite_difference_qvel(q, c.fps)
            k = forward_kinematics(q, v)
            qpos.append(q), qvel.append(v)
            bp.append(k.body_pos), bq.append(k.body_quat), bv.append(k.body_vel), bw.append(k.body_ang_vel)
            if c.has_object:
                ov = finite_difference_qvel(np.concatenate((c.object_pos, c.object_quat, np.zeros((c.num_frames, 28))), 1), c.fps)
                ow = Rotation.from_quat(c.object_quat, scalar_first=True).apply(ov[:, 3:6])
                opos.append(c.object_pos), oquat.append(c.object_quat), ovel.append(ov[:, :3]), oang.append(ow)
            else:
                t = c.num_frames
                opos.append(np.zeros((t, 3))), oquat.append(np.tile([1.0, 0, 0, 0], (t, 1)))
                ovel.append(np.zeros((t, 3))), oang.append(np.zeros((t, 3)))
        cat = lambda xs: np.concatenate(xs, axis=0)  # noqa: E731
        self.qpos, self.qvel = cat(qpos), cat(qvel)
        self.body_pos, self.body_quat, self.body_vel, self.body_ang_vel = cat(bp), cat(bq), cat(bv), cat(bw)
        self.object_pos, self.object_quat, self.object_vel, self.object_ang_vel = cat(opos), cat(oquat), cat(ovel), cat(oang)
        # Per-frame AMP features (the same function the env uses for info["amp_obs"]).
        self.key_pos = self.body_pos[:, KEY_BODY_INDEX]
        self.frame_amp = self._amp_from(self.qpos, self.qvel, self.body_quat[:, 0], self.key_pos)

    @staticmethod
    def _amp_from(qpos: np.ndarray, qvel: np.ndarray, root_quat: np.ndarray, key_pos: np.ndarray) -> np.ndarray:
        # qvel angular velocity is local to the root; amp_features wants it world-frame.
        return amp_features(qpos[:, 0:3], qpos[:, 3:7], qvel[:, 0:3], quat_rotate(root_quat, qvel[:, 3:6]),
                            qpos[:, 7:], qvel[:, 6:], key_pos)

    # ---- sampling -----------------------------------------------------------------------------
    @property
    def num_clips(self) -> int:
        return len(self.clips)

    @property
    def clip_names(self) -> list[str]:
        return [c.name for c in self.clips]

    def sample_clips(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Clip indices (n,) drawn with probability = normalised weight."""
        return rng.choice(self.num_clips, size=n, p=self.weights)

    def sample_times(self, clip_ids: np.ndarray, rng: np.random.Generator, end_margin: float = 0.0) -> np.ndarray:
        """Uniform times in [0, duration − end_margin] (clamped at 0) of each clip."""
        span = np.maximum(self.durations[clip_ids] - end_margin, 0.0)
        return rng.random(len(clip_ids)) * span

    def sample(self, n: int, rng: np.random.Generator, end_margin: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        ids = self.sample_clips(n, rng)
        return ids, self.sample_times(ids, rng, end_margin)

    def _frames(self, clip_ids: np.ndarray, times: np.ndarray):
        clip_ids = np.asarray(clip_ids, dtype=np.int64)
        times = np.asarray(times, dtype=np.float64)
        t = np.clip(times, 0.0, self.durations[clip_ids])
        f = t * self.fps[clip_ids]
        last = self.num_frames[clip_ids] - 1
        i0 = np.minimum(np.floor(f + 1e-9).astype(np.int64), last)  # 1e-9: exact frame times hit frame i
        i1 = np.minimum(i0 + 1, last)
        w = np.clip(f - i0, 0.0, 1.0)
        off = self.frame_offset[clip_ids]
        return off + i0, off + i1, w

    def state(self, clip_ids: np.ndarray, times: np.ndarray) -> dict[str, np.ndarray]:
        """Interpolated state at (clip, time): slerp rotations, linear everything else.

        Keys: qpos (n,35), qvel (n,34) (MuJoCo free-joint convention: angular velocity local to
        the root), root_pos, root_quat, root_vel, root_ang_vel (world), dof_pos, dof_vel,
        body_pos/body_quat/body_vel/body_ang_vel (n,15,·) world, key_body_pos (n,4,3),
        has_object (n,), object_pos, object_quat, object_vel, object_ang_vel, object_size.
        """
        g0, g1, w = self._frames(clip_ids, times)
        qpos = _lerp(self.qpos[g0], self.qpos[g1], w)
        qpos[:, 3:7] = quat_slerp(self.qpos[g0, 3:7], self.qpos[g1, 3:7], w)
        qvel = _lerp(self.qvel[g0], self.qvel[g1], w)
        body_quat = quat_slerp(self.body_quat[g0], self.body_quat[g1], w[:, None])
        body_pos = _lerp(self.body_pos[g0], self.body_pos[g1], w)
        ids = np.asarray(clip_ids, dtype=np.int64)
        return {
            "qpos": qpos, "qvel": qvel,
            "root_pos": qpos[:, 0:3], "root_quat": qpos[:, 3:7], "dof_pos": qpos[:, 7:],
            "root_vel": qvel[:, 0:3], "root_ang_vel": quat_rotate(qpos[:, 3:7], qvel[:, 3:6]), "dof_vel": qvel[:, 6:],
            "body_pos": body_pos, "body_quat": body_quat,
            "body_vel": _lerp(self.body_vel[g0], self.body_vel[g1], w),
            "body_ang_vel": _lerp(self.body_ang_vel[g0], self.body_ang_vel[g1], w),
            "key_body_pos": body_pos[:, KEY_BODY_INDEX],
            "has_object": self.clip_has_object[ids],
            "object_pos": _lerp(self.object_pos[g0], self.object_pos[g1], w),
            "object_quat": quat_slerp(self.object_quat[g0], self.object_quat[g1], w),
            "object_vel": _lerp(self.object_vel[g0], self.object_vel[g1], w),
            "object_ang_vel": _lerp(self.object_ang_vel[g0], self.object_ang_vel[g1], w),
            "object_size": self.object_size[ids],
        }

    def amp_features(self, clip_ids: np.ndarray, times: np.ndarray) -> np.ndarray:
        """AMP features (n, 105) of single frames at (clip, time)."""
        # Lean path (only what the features need): this is the discriminator's hot loop.
        g0, g1, w = self._frames(clip_ids, times)
        qpos = _lerp(self.qpos[g0], self.qpos[g1], w)
        qpos[:, 3:7] = quat_slerp(self.qpos[g0, 3:7], self.qpos[g1, 3:7], w)
        qvel = _lerp(self.qvel[g0], self.qvel[g1], w)
        key = _lerp(self.key_pos[g0], self.key_pos[g1], w)
        return self._amp_from(qpos, qvel, qpos[:, 3:7], key)

    def amp_obs(self, clip_ids: np.ndarray, times: np.ndarray, num_steps: int | None = None) -> np.ndarray:
        """Stacked AMP features (n, K·105) of frames t, t+dt, …, t+(K−1)dt, oldest first."""
        k = self.amp_obs_steps if num_steps is None else int(num_steps)
        ids = np.repeat(np.asarray(clip_ids, dtype=np.int64), k)
        t = (np.asarray(times, dtype=np.float64)[:, None] + self.dt * np.arange(k)).reshape(-1)
        return self.amp_features(ids, t).reshape(-1, k * AMP_FRAME_DIM)

    def sample_amp_obs(self, n: int, rng: np.random.Generator, num_steps: int | None = None) -> np.ndarray:
        """Demo AMP observations for the discriminator: (n, K·105), frames oldest first."""
        k = self.amp_obs_steps if num_steps is None else int(num_steps)
        ids, t = self.sample(n, rng, end_margin=(k - 1) * self.dt)
        return self.amp_obs(ids, t, k)

    def sample_states(self, n: int, rng: np.random.Generator, clip_ids: np.ndarray | None = None,
                      times: np.ndarray | None = None, end_margin: float = 0.0) -> dict[str, np.ndarray]:
        """Reference states for reset: ``state()`` of sampled (clip, time) plus clip_id and time.

        Object poses are in the same world frame as the humanoid (so the clip's relative pose is
        kept); ``has_object`` marks HOI frames. Move both together with ``place_states``.
        """
        if clip_ids is None:
            clip_ids = self.sample_clips(n, rng)
        clip_ids = np.asarray(clip_ids, dtype=np.int64)
        if times is None:
            times = self.sample_times(clip_ids, rng, end_margin)
        out = self.state(clip_ids, times)
        out["clip_id"] = clip_ids
        out["time"] = np.asarray(times, dtype=np.float64)
        return out


def place_states(states: dict[str, np.ndarray], root_xy: np.ndarray, heading: np.ndarray) -> dict[str, np.ndarray]:
    """Rigidly move sampled states (humanoid and object together) so the root is at ``root_xy``
    (n, 2) with yaw ``heading`` (n,); heights are kept. Returns a new dict."""
    s = {k: np.array(v, copy=True) for k, v in states.items()}
    root = states["qpos"][:, 0:3]
    dq = quat_from_yaw(np.asarray(heading, dtype=np.float64) - yaw_of(states["qpos"][:, 3:7]))  # (n, 4)
    shift = np.concatenate((np.asarray(root_xy, dtype=np.float64), root[:, 2:3]), axis=1)

    def move(p: np.ndarray) -> np.ndarray:  # world points (n, [K,] 3)
        d = dq if p.ndim == 2 else dq[:, None]
        r = root if p.ndim == 2 else root[:, None]
        sh = shift if p.ndim == 2 else shift[:, None]
        return quat_rotate(d, p - r) + sh

    s["qpos"][:, 0:3] = shift
    s["qpos"][:, 3:7] = quat_mul(dq, states["qpos"][:, 3:7])
    s["qvel"][:, 0:3] = quat_rotate(dq, states["qvel"][:, 0:3])  # angular part is root-local: unchanged
    s["root_pos"], s["root_quat"] = s["qpos"][:, 0:3], s["qpos"][:, 3:7]
    s["root_vel"] = s["qvel"][:, 0:3]
    s["root_ang_vel"] = quat_rotate(dq, states["root_ang_vel"])
    s["body_pos"] = move(states["body_pos"])
    s["body_quat"] = quat_mul(dq[:, None], states["body_quat"])
    s["body_vel"] = quat_rotate(dq[:, None], states["body_vel"])
    s["body_ang_vel"] = quat_rotate(dq[:, None], states["body_ang_vel"])
    s["key_body_pos"] = s["body_pos"][:, KEY_BODY_INDEX]
    s["object_pos"] = move(states["object_pos"])
    s["object_quat"] = quat_mul(dq, states["object_quat"])
    s["object_vel"] = quat_rotate(dq, states["object_vel"])
    s["object_ang_vel"] = quat_rotate(dq, states["object_ang_vel"])
    return s
