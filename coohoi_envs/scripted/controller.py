"""Scripted squeeze-and-lift (SPEC §8): PD joint targets that press an object between the sphere
hands and raise it, plus a test world with the humanoids' pelvises held by weld equalities.

The script plans in the world frame from the object's rest pose: per agent, two grasp points on
the object's surface (found by ray casts across the agent's handle), then per control step a
damped least-squares IK on abdomen pitch + both arms puts the hand targets ``squeeze`` metres
*inside* the surfaces (the PD error is the squeeze force) and, in the lift phase, ``lift`` metres
higher. PD alone sags under load, so the measured rise is below ``lift`` (docs/physics.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from ..humanoid import DOF_NAMES
from ..objects import ObjectAsset, assign_handles
from ..scene import PhysicsConfig
from .squeeze_plan import (  # noqa: F401  (re-exported: fixture pieces other tests use)
    CLEARANCE, DROPS, HAND_RADIUS, IK_DOFS, MAX_GRASPS, STANDOFFS, AgentRig, SqueezeConfig, SqueezeWorld,
    _compose, _feasibility, _grasp_candidates, _ik_in_dof, _solve_ik, add_floor, add_object,
)

def build_drop_world(asset: ObjectAsset, height: float = 0.5, physics: PhysicsConfig | None = None,
                     mass: float | None = None) -> mujoco.MjModel:
    """Floor + the object with its lowest point ``height`` above the floor."""
    spec = mujoco.MjSpec()
    add_floor(spec, physics or PhysicsConfig())
    add_object(spec, asset, (0.0, 0.0, asset.rest_height + height), mass)
    return spec.compile()


def build_squeeze_world(
    asset: ObjectAsset,
    num_agents: int = 1,
    physics: PhysicsConfig | None = None,
    handles: tuple[int, ...] | None = None,
    mass: float | None = None,
    config: SqueezeConfig | None = None,
) -> SqueezeWorld:
    """Floor, the object at rest at the origin, and ``num_agents`` humanoids with welded pelvises,
    each placed at its handle (``handles``, default ``assign_handles`` or handle 0) with its hands
    just outside the two grasp surfaces (arms pre-posed by IK, so no reach phase is needed)."""
    physics = physics or PhysicsConfig()
    config = config or SqueezeConfig()
    if handles is None:
        handles = assign_handles(asset, num_agents) or tuple(range(num_agents))
    handles = tuple(int(h) for h in handles)
    if len(handles) != num_agents or not all(0 <= h < len(asset.handles) for h in handles):
        raise ValueError(f"handles={handles} must be {num_agents} indices into the {len(asset.handles)} handles")
    obj_pos = np.array([0.0, 0.0, asset.rest_height])
    probe = build_drop_world(asset, 0.0, physics, mass)  # object alone, for ray casts
    pdata = mujoco.MjData(probe)
    mujoco.mj_forward(probe, pdata)
    com = pdata.xipos[probe.body("object").id].copy()
    cands = [_grasp_candidates(probe, pdata, asset, obj_pos, com, h, num_agents, config) for h in handles]
    plans = [c[0] for c in cands]
    poses = [(0.2, 0.3)] * num_agents
    world = _compose(asset, plans, physics, mass, poses)
    for i in range(num_agents):  # agents are far apart: place each on its own
        for plan in cands[i][:MAX_GRASPS]:  # preferred grasp first; the first one some pose reaches wins
            scored = [(s, (so, dr)) for so in STANDOFFS for dr in DROPS
                      if (s := _feasibility(world, i, plan, so, dr, config)) is not None]
            if scored:
                plans[i], poses[i] = plan, min(scored, key=lambda x: x[0])[1]
                break
        else:
            raise ValueError(f"no welded pose reaches a grasp of object {asset.name!r} at handle {handles[i]}")
    world = _compose(asset, plans, physics, mass, poses)
    for i in range(num_agents):
        _feasibility(world, i, plans[i], *poses[i], config, commit=True)
    world.handles = handles
    world.poses = poses
    return world



class SqueezeScript:
    """Per control step PD targets for every rig of a SqueezeWorld (see module docstring)."""

    def __init__(self, world: SqueezeWorld, config: SqueezeConfig | None = None) -> None:
        self.world = world
        self.cfg = config or SqueezeConfig()
        self._kin = mujoco.MjData(world.model)
        self._ik_cols = _ik_in_dof()
        self._bias = np.zeros((len(world.rigs), 2, 3))  # integral of the hand error (track_gain)

    def hand_targets(self, rig: AgentRig, t: float) -> np.ndarray:
        """(2, 3) world hand targets at time ``t`` since reset."""
        c = self.cfg
        pre = rig.surfaces + rig.outward * (HAND_RADIUS + c.approach_gap)
        sq = rig.surfaces + rig.outward * (HAND_RADIUS - c.squeeze)
        t1 = c.settle_time
        t2 = t1 + c.squeeze_time
        t3 = t2 + c.lift_time
        if t < t1:
            return pre
        if t < t2:
            return pre + _smooth((t - t1) / c.squeeze_time) * (sq - pre)
        return sq + np.array([0.0, 0.0, c.lift]) * _smooth((t - t2) / max(c.lift_time, 1e-9) if t < t3 else 1.0)

    def targets(self, data: mujoco.MjData, t: float) -> np.ndarray:
        """(A, 28) joint targets; IK starts from the measured torso/pelvis state in ``data``."""
        out = np.zeros((len(self.world.rigs), len(DOF_NAMES)))
        self._kin.qpos[:] = data.qpos
        for i, rig in enumerate(self.world.rigs):
            target = self.hand_targets(rig, t)
            if self.cfg.track_gain > 0:
                err = target - data.xpos[list(rig.hands)]
                err -= np.sum(err * rig.outward, axis=1, keepdims=True) * rig.outward  # the squeeze error is wanted
                self._bias[i] += self.cfg.track_gain * err
                target = target + self._bias[i]
            _solve_ik(self.world.model, self._kin, rig, target, self.cfg.ik_iters)
            out[i] = rig.base_targets
            out[i, self._ik_cols] = rig.q_ik
        return out

    def apply(self, data: mujoco.MjData, t: float) -> None:
        for rig, tgt in zip(self.world.rigs, self.targets(data, t)):
            data.ctrl[rig.ctrl] = tgt


def _smooth(x: float) -> float:
    x = min(max(x, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


@dataclass(frozen=True)
class SqueezeResult:
    """Measured figures of one scripted squeeze (metres, degrees, newtons).

    Slip is sliding at the grip: the drift, relative to the mean hand position, of the object's
    material point that sat at the mean hand position at the reference time (turning about the
    grip line is not slip). ``*_com_drift`` is the same for the object's centre of mass, which
    also counts that turning.
    """

    lift: float  # object rise at the end of the hold
    min_hold_lift: float  # lowest object rise during the hold
    hand_rise: float  # mean hand rise, squeeze end → hold end
    hold_slip: float  # max slip during the hold (reference: hold start)
    lift_slip: float  # max slip from squeeze end (lift + hold)
    hold_com_drift: float
    tilt_deg: float  # max object tilt during the hold
    max_penetration: float  # deepest hand-object contact
    mean_normal_force: float  # per hand, during the hold
    ok: bool  # finite state throughout


def run_squeeze(world: SqueezeWorld, config: SqueezeConfig | None = None, frames=None) -> SqueezeResult:
    """Run the script for ``config.duration`` seconds and measure lift and slip.

    ``frames``: optional callable(data) called once per control step (for rendering).
    """
    cfg = config or SqueezeConfig()
    m = world.model
    d = mujoco.MjData(m)
    world.reset(d)
    script = SqueezeScript(world, cfg)
    dt_ctrl = 1.0 / 30.0
    skip = max(1, int(round(dt_ctrl / m.opt.timestep)))
    ob = world.object_body
    z0 = d.xipos[ob][2]
    hands = np.array([h for r in world.rigs for h in r.hands])
    hand_geoms = set(np.flatnonzero(np.isin(m.geom_bodyid, hands)).tolist())
    t_sq = cfg.settle_time + cfg.squeeze_time
    t_hold = t_sq + cfg.lift_time
    ref_sq = ref_hold = com_hold = hand_sq = None
    hold_slip = lift_slip = com_drift = tilt = pen = 0.0
    forces: list[float] = []
    min_lift = np.inf
    ok = True
    f6 = np.zeros(6)

    def local(point: np.ndarray) -> np.ndarray:  # world point → object frame
        return d.xmat[ob].reshape(3, 3).T @ (point - d.xpos[ob])

    def drift(p_local: np.ndarray, hand_mean: np.ndarray) -> float:
        return float(np.linalg.norm(d.xpos[ob] + d.xmat[ob].reshape(3, 3) @ p_local - hand_mean))

    for k in range(int(round(cfg.duration / dt_ctrl))):
        script.apply(d, k * dt_ctrl)
        for _ in range(skip):
            mujoco.mj_step(m, d)
        if not np.isfinite(d.qpos).all():
            ok = False
            break
        t = (k + 1) * dt_ctrl
        hand_mean = d.xpos[hands].mean(axis=0)
        if ref_sq is None and t >= t_sq:
            ref_sq, hand_sq = local(hand_mean), hand_mean.copy()
        if ref_sq is not None:
            lift_slip = max(lift_slip, drift(ref_sq, hand_mean))
        if t >= t_hold:
            if ref_hold is None:
                ref_hold, com_hold = local(hand_mean), d.xipos[ob] - hand_mean
            hold_slip = max(hold_slip, drift(ref_hold, hand_mean))
            com_drift = max(com_drift, float(np.linalg.norm(d.xipos[ob] - hand_mean - com_hold)))
            min_lift = min(min_lift, float(d.xipos[ob][2] - z0))
            tilt = max(tilt, float(np.degrees(np.arccos(np.clip(d.xmat[ob][8], -1, 1)))))
            fsum = 0.0
            for c in range(d.ncon):
                con = d.contact[c]
                if (con.geom1 in hand_geoms) != (con.geom2 in hand_geoms):
                    mujoco.mj_contactForce(m, d, c, f6)
                    fsum += f6[0]
                    pen = max(pen, -float(con.dist))
            forces.append(fsum / len(hands))
        if frames is not None:
            frames(d)
    return SqueezeResult(
        lift=float(d.xipos[ob][2] - z0), min_hold_lift=float(min_lift),
        hand_rise=float(d.xpos[hands].mean(axis=0)[2] - hand_sq[2]) if hand_sq is not None else 0.0,
        hold_slip=hold_slip, lift_slip=lift_slip, hold_com_drift=com_drift, tilt_deg=tilt, max_penetration=pen,
        mean_normal_force=float(np.mean(forces)) if forces else 0.0, ok=ok,
    )
