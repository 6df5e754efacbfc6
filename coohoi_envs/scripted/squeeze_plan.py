"""Planning for the scripted squeeze (``scripted.py``): fixture pieces, grasp search by ray
casts, welded-pose search and the arm IK. Private helpers; the public API is ``scripted``."""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from ..humanoid import DOF_NAMES, standing_root_height
from ..objects import ObjectAsset
from ..rotations import quat_from_yaw, quat_rotate
from ..scene import FLOOR_BIT, PhysicsConfig, humanoid_spec

HAND_RADIUS = 0.04
IK_DOFS = ("abdomen_y", "right_shoulder_x", "right_shoulder_y", "right_shoulder_z", "right_elbow",
           "left_shoulder_x", "left_shoulder_y", "left_shoulder_z", "left_elbow")
# Nominal posture the IK is pulled towards: torso pitched forward, upper arms abducted and
# elbows bent, so the elbows stay out and the forearms clear the object's top edges (SPEC §2).
IK_NOMINAL = np.radians([35.0, -30.0, -30.0, 0.0, -45.0, 30.0, -30.0, 0.0, -45.0])
LEG_LENGTH = 0.421546 + 0.40987
ELBOW_OUT = 0.06  # elbow this far outside its hand, along the squeeze normal, m
CLEARANCE = 0.01  # min gap between the object and any non-hand geom in the planned poses, m


@dataclass(frozen=True)
class SqueezeConfig:
    """Timing and amplitudes of the scripted squeeze (metres, seconds)."""

    squeeze: float = 0.04  # each hand target goes this far past the surface it presses
    lift: float = 0.3  # hand targets rise this much
    grasp_height: float | None = None  # grasp height above the floor; None: 80 % (one agent) or 50 % up the handle band
    approach_gap: float = 0.03  # hands start this far outside the surfaces
    settle_time: float = 0.3
    squeeze_time: float = 0.5
    lift_time: float = 1.2
    hold_time: float = 2.0
    ik_iters: int = 6
    track_gain: float = 0.1  # integral feedback on the hands' error, not along the squeeze (per control step)

    def __post_init__(self) -> None:
        for name in ("squeeze", "lift", "approach_gap", "settle_time", "squeeze_time", "lift_time", "hold_time"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"SqueezeConfig.{name}={v!r} must be finite and >= 0")

    @property
    def duration(self) -> float:
        return self.settle_time + self.squeeze_time + self.lift_time + self.hold_time


@dataclass
class AgentRig:
    """Addresses of one humanoid in a compiled model, and its grasp plan (world frame)."""

    prefix: str
    pelvis: int
    hands: tuple[int, int]  # right, left body ids
    ik_qpos: np.ndarray  # (9,) qpos addresses of IK_DOFS
    ik_dof: np.ndarray  # (9,) dof addresses
    ik_low: np.ndarray
    ik_high: np.ndarray
    ctrl: np.ndarray  # (28,) actuator ids in DOF order
    dof_qpos: np.ndarray  # (28,) qpos addresses in DOF order
    base_targets: np.ndarray  # (28,) targets of the joints the IK does not drive (legs, neck...)
    surfaces: np.ndarray = field(default_factory=lambda: np.zeros((2, 3)))  # right, left grasp points
    outward: np.ndarray = field(default_factory=lambda: np.zeros((2, 3)))  # unit normals, object → hand
    q_ik: np.ndarray = field(default_factory=lambda: IK_NOMINAL.copy())
    root_qpos: int = 0


@dataclass
class SqueezeWorld:
    """A compiled squeeze fixture: welded humanoids, free object, and their plan."""

    model: mujoco.MjModel
    asset: ObjectAsset
    rigs: list[AgentRig]
    handles: tuple[int, ...]
    object_body: int
    qpos_init: np.ndarray
    ctrl_init: np.ndarray
    poses: list = field(default_factory=list)  # per agent (standoff from the handle face, squat drop), m

    def reset(self, data: mujoco.MjData) -> None:
        mujoco.mj_resetData(self.model, data)
        data.qpos[:] = self.qpos_init
        data.ctrl[:] = self.ctrl_init
        for rig in self.rigs:
            rig.q_ik = data.qpos[rig.ik_qpos].copy()
        mujoco.mj_forward(self.model, data)


def add_floor(spec: mujoco.MjSpec, physics: PhysicsConfig) -> None:
    """SPEC §1 options and the floor of scene.build_scene (same friction, same contact bits)."""
    physics.apply(spec.option)
    floor = spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05])
    floor.contype = FLOOR_BIT
    floor.conaffinity = 0xFFFF
    floor.friction = [1.0, 0.005, 0.0001]


def add_object(spec: mujoco.MjSpec, asset: ObjectAsset, pos, mass: float | None = None) -> mujoco.MjsBody:
    """The object as a free body at ``pos`` (mass overrides the asset's)."""
    if mass is not None:
        from dataclasses import replace
        asset = replace(asset, mass=float(mass))
    body = spec.worldbody.add_body(name="object", pos=list(pos))
    body.add_freejoint(name="object_root")
    asset.add_to_body(body, prefix="object", collide=True, spec=spec)
    for g in body.geoms:
        g.contype = FLOOR_BIT
        g.conaffinity = 0xFFFF
    return body


MAX_GRASPS = 12
END_GRIP_INSET = 0.15  # several agents: grip line this far inside the agent's face, m
STANDOFFS = (0.12, 0.2, 0.28)  # pelvis centre → the handle's outer face, m
DROPS = (0.15, 0.3, 0.45, 0.55)  # pelvis below standing height (a squat), m


def _grasp_candidates(m, d, asset, obj_pos, com, h_idx, num_agents, cfg) -> list[dict]:
    """Grasps for one handle: pairs of vertical faces across it, best first.

    Preferred: the grasp line through the centre of mass (one agent) or END_GRIP_INSET inside
    the agent's face (several agents), at ``cfg.grasp_height`` or 80 % up the handle band;
    then the nearest others, 4 cm apart in depth and 5 cm in height.
    """
    h = asset.handles[h_idx]
    fx = quat_rotate(h.quat, np.array([1.0, 0, 0]))
    fy = quat_rotate(h.quat, np.array([0, 1.0, 0]))
    held = obj_pos + h.center
    # one agent: through the COM (no torque about the grip line); several: near the agent's
    # own face (the other agents' grips balance the torque, and the ends are easiest to reach)
    u0 = float(np.dot(com - held, fx)) if num_agents == 1 else -h.half_extents[0] + END_GRIP_INSET
    u0 = float(np.clip(u0, -h.half_extents[0] + 0.05, h.half_extents[0] - 0.05))
    # one agent grips high (the object hangs below the grip line, stable); several grip at
    # mid-height, where the hands cannot slide off the top when the heavier object lags
    frac = 0.8 if num_agents == 1 else 0.5
    z0 = cfg.grasp_height if cfg.grasp_height is not None else held[2] + frac * h.half_extents[2]
    z0 = min(z0, obj_pos[2] + asset.half_extents[2] - 0.02)
    us = np.arange(-h.half_extents[0] + 0.03, h.half_extents[0] - 0.029, 0.04)
    zs = z0 - np.arange(0.0, 0.3, 0.05)
    keys = [(abs(z - z0) + abs(u - u0), z, u) for z in zs if z > 0.1 for u in us]
    reach = h.half_extents[1] + 0.3
    out = []
    for _, z, u in sorted(keys):
        c = held + fx * u
        c[2] = z
        pts = [_face_point(m, d, c, s * fy, reach, 0.3 + 0.12) for s in (-1.0, 1.0)]  # right hand on -y, left on +y
        if pts[0] is not None and pts[1] is not None:
            out.append({"handle": h, "held": held, "fx": fx, "fy": fy, "surfaces": np.array(pts),
                        "outward": np.array([-fy, fy])})
    if not out:
        raise ValueError(f"object {asset.name!r} handle {h_idx}: no pair of vertical faces to squeeze")
    return out


_GEOMGROUP = np.array([1, 0, 0, 0, 0, 0], dtype=np.uint8)  # object + floor (humanoid geoms are group 1)


def _face_point(m, d, c: np.ndarray, out_dir: np.ndarray, reach: float, max_dist: float) -> np.ndarray | None:
    """Where a ray cast inward from ``reach`` outside ``c`` (along -``out_dir``) meets the object,
    if that face is vertical around the hand's centre (±1.5 cm hit within 2 cm) and not deep inside."""
    hits = []
    for dz in (0.0, -0.015, 0.015):
        start = c + out_dir * reach + np.array([0.0, 0.0, dz])
        gid = np.zeros(1, dtype=np.int32)
        dist = mujoco.mj_ray(m, d, start, -out_dir, _GEOMGROUP, 1, -1, gid)
        if dist < 0 or dist > max_dist:
            return None
        hits.append(dist)
    if max(hits) - min(hits) > 0.02:
        return None
    return c + out_dir * (reach - hits[0])


def _root_pose(plan: dict, standoff: float, drop: float) -> tuple[np.ndarray, np.ndarray]:
    """Pelvis position and orientation: facing the handle, ``standoff`` outside its outer face."""
    h, fx = plan["handle"], plan["fx"]
    mid = plan["surfaces"].mean(axis=0)
    outer = plan["held"] - fx * h.half_extents[0]
    pos = mid + fx * (float(np.dot(outer - mid, fx)) - standoff)
    pos[2] = standing_root_height() - drop
    return pos, quat_from_yaw(np.array(np.arctan2(fx[1], fx[0])))


def _leg_targets(drop: float) -> np.ndarray:
    """A squat that lowers the pelvis by ``drop`` with the feet flat (cosmetic: legs do not collide)."""
    a = float(np.arccos(np.clip(1.0 - drop / LEG_LENGTH, 0.2, 1.0)))
    base = np.zeros(len(DOF_NAMES))
    for side in ("right", "left"):
        base[DOF_NAMES.index(f"{side}_hip_y")] = -a
        base[DOF_NAMES.index(f"{side}_knee")] = 2 * a
        base[DOF_NAMES.index(f"{side}_ankle_y")] = -a
    return base


def _compose(asset, plans, physics, mass, poses) -> SqueezeWorld:
    spec = mujoco.MjSpec()
    spec.modelname = "squeeze_world"
    add_floor(spec, physics)
    spec.stat.extent = 3.0
    spec.worldbody.add_light(name="sun", pos=[0, 0, 6], dir=[0.2, 0.3, -1],
                             type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, castshadow=False)
    n = len(plans)
    for i, (plan, (standoff, drop)) in enumerate(zip(plans, poses)):
        child = humanoid_spec(i, n)
        for g in child.geoms:
            if g.name.split("_")[-1] in ("thigh", "shin", "foot"):
                g.contype = g.conaffinity = 0  # legs only pose: the weld carries the body
        pos, quat = _root_pose(plan, standoff, drop)
        pos[2] -= child.body("pelvis").pos[2]  # the frame offsets the pelvis' own pos
        frame = spec.worldbody.add_frame(pos=pos.tolist(), quat=quat.tolist())
        spec.attach(child, prefix=f"humanoid_{i}/", frame=frame)
        eq = spec.add_equality(name=f"humanoid_{i}/pelvis_weld", type=mujoco.mjtEq.mjEQ_WELD)
        eq.objtype = mujoco.mjtObj.mjOBJ_BODY
        eq.name1 = f"humanoid_{i}/pelvis"  # to the world, at the pose it has in qpos0
        eq.solref = [2 * physics.timestep, 1.0]  # as stiff as MuJoCo's safe limit allows
        eq.solimp = [0.99, 0.999, 0.001, 0.5, 2.0]  # near-hard: the pelvis must not sag under the load
        eq.data = np.array([0.0] * 10 + [1.0, 0.0])  # anchor 0, relpose from qpos0, torquescale 1 (MjSpec's default anchor is not 0)
    add_object(spec, asset, (0.0, 0.0, asset.rest_height), mass)
    model = spec.compile()
    rigs = []
    for i, (plan, (_, drop)) in enumerate(zip(plans, poses)):
        p = f"humanoid_{i}/"
        joints = [model.joint(p + nm) for nm in IK_DOFS]
        rigs.append(AgentRig(
            prefix=p, pelvis=model.body(p + "pelvis").id,
            hands=(model.body(p + "right_hand").id, model.body(p + "left_hand").id),
            ik_qpos=np.array([j.qposadr[0] for j in joints]), ik_dof=np.array([j.dofadr[0] for j in joints]),
            ik_low=np.array([j.range[0] for j in joints]) + 0.02, ik_high=np.array([j.range[1] for j in joints]) - 0.02,
            ctrl=np.array([model.actuator(p + nm).id for nm in DOF_NAMES]),
            dof_qpos=np.array([model.joint(p + nm).qposadr[0] for nm in DOF_NAMES]),
            base_targets=_leg_targets(drop), surfaces=plan["surfaces"], outward=plan["outward"],
            root_qpos=int(model.joint(p + "root").qposadr[0]),
        ))
    qpos = model.qpos0.copy()
    ctrl = np.zeros(model.nu)
    for rig in rigs:
        qpos[rig.dof_qpos] = rig.base_targets
        ctrl[rig.ctrl] = rig.base_targets
    return SqueezeWorld(model, asset, rigs, tuple(), model.body("object").id, qpos, ctrl)


def _feasibility(world: SqueezeWorld, i: int, plan: dict, standoff: float, drop: float, cfg: SqueezeConfig,
                 commit: bool = False) -> float | None:
    """Place agent ``i`` (kinematically) and IK its arms to the lifted, squeezed and pre-grasp
    hand targets; None if unreachable or a non-hand geom comes within 3 cm of the object.
    Lower scores are postures nearer the nominal one. ``commit`` stores the pre-grasp pose as
    the world's initial state."""
    m, rig = world.model, world.rigs[i]
    rig.surfaces, rig.outward = plan["surfaces"], plan["outward"]
    d = mujoco.MjData(m)
    d.qpos[:] = world.qpos_init
    pos, quat = _root_pose(plan, standoff, drop)
    d.qpos[rig.root_qpos:rig.root_qpos + 3] = pos
    d.qpos[rig.root_qpos + 3:rig.root_qpos + 7] = quat
    legs = _leg_targets(drop)
    d.qpos[rig.dof_qpos] = legs
    rig.q_ik = IK_NOMINAL.copy()
    lift = np.array([0.0, 0.0, cfg.lift])
    pre = rig.surfaces + rig.outward * (HAND_RADIUS + cfg.approach_gap)
    sq = rig.surfaces + rig.outward * (HAND_RADIUS - cfg.squeeze)
    touch = rig.surfaces + rig.outward * HAND_RADIUS
    score = 0.0
    # the squeezed targets lie inside the object (the hands stop at its surface), so clearance
    # is checked with the hands on the surface; the last solve is the pre-grasp initial pose
    # (target, clearance checked, tolerance): the pre-grasp only sets where the hands start
    for target, clear, tol in ((sq + lift, False, 0.01), (touch + lift, True, 0.01), (sq, False, 0.015),
                               (touch, True, 0.015), (pre, True, 0.03)):
        if _solve_ik(m, d, rig, target, iters=30, tol=1e-3) > 0.08:  # hopeless: stop early
            return None
        if _solve_ik(m, d, rig, target, iters=70, tol=1e-3) > tol:
            return None
        score += float(np.sum((rig.q_ik - IK_NOMINAL) ** 2))
        mujoco.mj_kinematics(m, d)
        if clear and _too_close(m, d, world, rig):
            return None
    if commit:
        rig.base_targets = legs
        world.qpos_init = d.qpos.copy()
        world.ctrl_init[rig.ctrl] = legs
        world.ctrl_init[rig.ctrl[_ik_in_dof()]] = rig.q_ik
    return score


def _too_close(m: mujoco.MjModel, d: mujoco.MjData, world: SqueezeWorld, rig: AgentRig) -> bool:
    own = np.flatnonzero([m.body(int(b)).name.startswith(rig.prefix) for b in m.geom_bodyid])
    obj = np.flatnonzero(m.geom_bodyid == world.object_body)
    for g in own:
        if m.geom_bodyid[g] in rig.hands or m.geom_contype[g] == 0:
            continue
        for og in obj:
            gap = np.linalg.norm(d.geom_xpos[g] - d.geom_xpos[og]) - m.geom_rbound[g] - m.geom_rbound[og]
            if gap > CLEARANCE:  # bounding spheres apart: skip the exact distance
                continue
            if mujoco.mj_geomDistance(m, d, int(g), int(og), 0.05, None) < CLEARANCE:
                return True
    return False


def _ik_in_dof() -> np.ndarray:
    return np.array([DOF_NAMES.index(n) for n in IK_DOFS])


def _pinv(J: np.ndarray, lam2: float = 1e-4) -> np.ndarray:
    return J.T @ np.linalg.inv(J @ J.T + lam2 * np.eye(J.shape[0]))


def _solve_ik(m: mujoco.MjModel, d: mujoco.MjData, rig: AgentRig, target: np.ndarray, iters: int,
              tol: float = 0.0) -> float:
    """Prioritised damped least squares on IK_DOFS: (1) hands (right, left) to ``target`` (2, 3);
    (2) in its null space, elbows ELBOW_OUT outside the hands (so forearms clear the object's
    top edges); (3) in what is left, the nominal posture. Warm-starts from ``rig.q_ik`` with
    the rest of ``d.qpos`` as given; updates ``rig.q_ik``; returns the worst hand error (m)."""
    jac = np.zeros((3, m.nv))
    q = rig.q_ik.copy()
    n = len(q)
    err = np.inf
    for it in range(iters):
        d.qpos[rig.ik_qpos] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        J1, e1, J2, e2 = [], [], [], []
        for k, body in enumerate(rig.hands):
            mujoco.mj_jacBody(m, d, jac, None, body)
            J1.append(jac[:, rig.ik_dof].copy())
            e1.append(target[k] - d.xpos[body])
            elbow = m.body_parentid[body]  # the lower arm body: its origin is the elbow
            mujoco.mj_jacBody(m, d, jac, None, elbow)
            out = rig.outward[k]
            J2.append(out @ jac[:, rig.ik_dof])
            e2.append(np.dot(target[k] - d.xpos[elbow], out) + ELBOW_OUT)
        J1, e1, J2, e2 = np.vstack(J1), np.concatenate(e1), np.vstack(J2), np.array(e2)
        err = float(np.max(np.linalg.norm(e1.reshape(2, 3), axis=1)))
        if err < tol and it >= 20:  # a few more steps let the elbow and posture tasks settle
            break
        free = np.ones(n)
        for _pass in range(2):  # a joint at its limit that the step pushes further is taken out
            S = np.diag(free)
            J1s, J2s = J1 @ S, J2 @ S
            P1 = _pinv(J1s)
            N1 = S - P1 @ J1s
            dq = P1 @ e1
            dq = dq + N1 @ _pinv(J2s @ N1, 1e-3) @ (e2 - J2s @ dq)
            J12 = np.vstack((J1s, J2s))
            dq = dq + 0.1 * (S - _pinv(J12) @ J12) @ (IK_NOMINAL - q)
            stuck = ((q <= rig.ik_low + 1e-6) & (dq < 0)) | ((q >= rig.ik_high - 1e-6) & (dq > 0))
            if not stuck.any():
                break
            free[stuck] = 0.0
        q = np.clip(q + np.clip(dq, -0.2, 0.2), rig.ik_low, rig.ik_high)
    rig.q_ik = q
    d.qpos[rig.ik_qpos] = q
    mujoco.mj_kinematics(m, d)
    return float(max(np.linalg.norm(target[k] - d.xpos[b]) for k, b in enumerate(rig.hands)))
