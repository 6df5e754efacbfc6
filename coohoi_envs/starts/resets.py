"""Episode initial conditions (SPEC §3): vectorised samplers over the worlds being reset."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ..config import CarryConfig
from ..objects import ObjectAsset, assign_handles
from ..rotations import quat_from_yaw, quat_rotate

MIN_CLEARANCE = 0.45  # humanoid spawn distance from the object's footprint, m
MIN_AGENT_GAP = 0.8  # between humanoids at spawn, m
SPAWN_TRIES = 8


@dataclass
class EpisodeDraw:
    """Random draws of one reset for n worlds × A agents."""

    scale: np.ndarray  # (n,)
    mass: np.ndarray  # (n,)
    handle: np.ndarray  # (n, A) handle indices
    object_pos: np.ndarray  # (n, 3)
    object_quat: np.ndarray  # (n, 4)
    target_pos: np.ndarray  # (n, 3)
    target_quat: np.ndarray  # (n, 4)
    agent_pos: np.ndarray  # (n, A, 2) xy of each root
    agent_yaw: np.ndarray  # (n, A)

    def take(self, rows) -> "EpisodeDraw":
        """A copy of the draws of ``rows`` (a slice or index array)."""
        return EpisodeDraw(**{f.name: getattr(self, f.name)[rows].copy() for f in fields(self)})


def _uniform(rng: np.random.Generator, bounds: tuple[float, float], shape) -> np.ndarray:
    lo, hi = bounds
    return rng.uniform(lo, hi, size=shape) if hi > lo else np.full(shape, float(lo))


def _outward(asset: ObjectAsset) -> np.ndarray:
    """(H, 3) each handle's outward face normal in the object frame (minus its frame's x axis)."""
    return -np.stack([quat_rotate(h.quat, np.array([1.0, 0.0, 0.0])) for h in asset.handles])


def facing_handle(asset: ObjectAsset, object_quat: np.ndarray, object_xy: np.ndarray,
                  agent_xy: np.ndarray) -> np.ndarray:
    """(n,) index of the handle whose face looks most directly at the agent (object centre → agent)."""
    normals = quat_rotate(object_quat[:, None, :], _outward(asset)[None])[..., :2]  # (n, H, 2) world
    to_agent = agent_xy - object_xy
    return np.argmax(np.einsum("nhi,ni->nh", normals, to_agent), axis=1)


def spawn_clearance(asset: ObjectAsset, scale: np.ndarray) -> np.ndarray:
    """(n,) the closest a humanoid spawns to the object's centre at size ``scale``, m."""
    return np.linalg.norm(asset.half_extents[:2]) * scale + MIN_CLEARANCE


def bring_closer(d: EpisodeDraw, rows: np.ndarray, asset: ObjectAsset, scale: float) -> None:
    """An approach curriculum: move the agents of ``rows`` (in place) along their line to the
    object so that their distance beyond the spawn clearance is ``scale`` of the drawn one."""
    if scale == 1.0 or rows.size == 0:
        return
    rel = d.agent_pos[rows] - d.object_pos[rows, None, :2]  # (k, A, 2)
    dist = np.linalg.norm(rel, axis=-1, keepdims=True)
    lo = spawn_clearance(asset, d.scale[rows])[:, None, None]
    new = lo + scale * np.maximum(dist - lo, 0.0)
    d.agent_pos[rows] = d.object_pos[rows, None, :2] + rel * (new / np.maximum(dist, 1e-9))


def sample_episode(cfg: CarryConfig, asset: ObjectAsset, n: int, rng: np.random.Generator) -> EpisodeDraw:
    """Draw n episodes' initial conditions under ``cfg.layout`` and ``cfg.handle`` (SPEC §3)."""
    A = cfg.num_agents
    aligned = cfg.layout == "aligned"
    scale = _uniform(rng, cfg.size_scale, n)
    mass = _uniform(rng, cfg.mass, n)
    fixed = assign_handles(asset, A)
    if fixed is None:
        handle = rng.integers(0, len(asset.handles), size=(n, A))
    else:
        handle = np.broadcast_to(np.array(fixed), (n, A)).copy()

    rest = asset.rest_height * scale
    # draws in a fixed order (a seed gives the same episodes whatever the layout reads them as)
    obj_yaw = _uniform(rng, cfg.object_yaw, n)
    t_dir = _uniform(rng, cfg.target_direction, n)
    t_dist = _uniform(rng, cfg.target_distance, n)
    t_yaw = _uniform(rng, cfg.target_yaw, n)

    dist = np.maximum(_uniform(rng, cfg.agent_distance, (n, A)), spawn_clearance(asset, scale)[:, None])
    if A == 1:
        base_dir = np.zeros((n, A))
        spread = np.pi
    else:
        # each agent starts on the side of its own handle: outward normal of the handle face
        outward = quat_rotate(quat_from_yaw(obj_yaw)[:, None, :], _outward(asset)[handle])
        base_dir = np.arctan2(outward[..., 1], outward[..., 0])
        spread = np.pi / 3
    theta = base_dir + rng.uniform(-spread, spread, (n, A))
    agent_pos = np.stack((dist * np.cos(theta), dist * np.sin(theta)), axis=-1)
    if A > 1:
        for _ in range(SPAWN_TRIES):
            gaps = np.linalg.norm(agent_pos[:, :, None] - agent_pos[:, None, :], axis=-1) + np.eye(A) * 1e9
            bad = gaps.min(axis=(1, 2)) < MIN_AGENT_GAP
            if not bad.any():
                break
            theta[bad] = base_dir[bad] + rng.uniform(-spread, spread, (int(bad.sum()), A))
            agent_pos[bad] = np.stack((dist[bad] * np.cos(theta[bad]), dist[bad] * np.sin(theta[bad])), axis=-1)
    agent_yaw = _uniform(rng, cfg.agent_yaw, (n, A))
    if aligned:  # single agent (config-checked): angles become offsets from the aligned geometry
        ahead = theta[:, 0] + np.pi  # direction agent → object
        agent_yaw = agent_yaw + ahead[:, None]
        out = _outward(asset)[handle[:, 0]]  # the drawn handle's face turns to the agent
        obj_yaw = obj_yaw + theta[:, 0] - np.arctan2(out[:, 1], out[:, 0])
        t_dir = t_dir + ahead
        t_yaw = t_yaw + obj_yaw
    object_quat = quat_from_yaw(obj_yaw)
    object_pos = np.stack((np.zeros(n), np.zeros(n), rest), axis=-1)
    target_pos = np.stack((t_dist * np.cos(t_dir), t_dist * np.sin(t_dir), rest), axis=-1)
    target_quat = quat_from_yaw(t_yaw)
    if cfg.handle == "facing" and fixed is None:
        handle[:, 0] = facing_handle(asset, object_quat, object_pos[:, :2], agent_pos[:, 0])
    return EpisodeDraw(scale, mass, handle, object_pos, object_quat, target_pos, target_quat, agent_pos, agent_yaw)
