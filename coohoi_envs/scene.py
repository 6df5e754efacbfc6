"""Build one MuJoCo world: floor, N humanoids, one object, a target marker (SPEC §1–3).

The scene is compiled once; the batched core (``core.py``) runs B copies of it. Index arrays
computed here let the core read every agent's bodies, joints and sensors with fancy indexing
instead of per-body Python loops.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from .humanoid import BODY_NAMES, DOF_NAMES, FALL_CONTACT_BODIES, HUMANOID_XML, standing_root_height
from .objects import ObjectAsset

MAX_AGENTS = 4
FLOOR_BIT = 1  # floor and object collide with everything; humanoid i owns bit 1 << (i + 1)
GRIP_BODIES = ("right_hand", "left_hand", "right_lower_arm", "left_lower_arm")
# the bodies whose weight on the object is a lean rather than a grip or a hug (CarryConfig.lean_bodies' default)
LEAN_BODIES = ("pelvis", "torso", "head")
# the bodies with an object distance sensor, in SceneIndex.object_contact's order: all but the grip's
OBJECT_CONTACT_BODIES = tuple(b for b in BODY_NAMES if b not in GRIP_BODIES)
# PhysicsConfig's named settings → (MuJoCo enum, its members' prefix): one table for the check and apply
_ENUM_SETTINGS = {"integrator": (mujoco.mjtIntegrator, "mjINT_"), "cone": (mujoco.mjtCone, "mjCONE_"),
                  "solver": (mujoco.mjtSolver, "mjSOL_"), "jacobian": (mujoco.mjtJacobian, "mjJAC_")}


@dataclass(frozen=True)
class PhysicsConfig:
    """Simulator settings; defaults are the grasp-holding recipe measured in SPEC §1."""

    timestep: float = 1.0 / 120.0
    control_hz: float = 30.0
    integrator: str = "implicitfast"
    cone: str = "elliptic"
    solver: str = "newton"
    impratio: float = 10.0
    iterations: int = 50
    ls_iterations: int = 20
    noslip_iterations: int = 0
    # the constraint Jacobian's layout; MuJoCo's "auto" picks dense below 60 DOFs, yet sparse costs
    # ≈ 23 % less CPU a 64-world step for one humanoid and its object (40 DOFs), same result (docs/physics.md)
    jacobian: str = "sparse"

    def __post_init__(self) -> None:
        if not self.timestep > 0:
            raise ValueError(f"physics.timestep must be > 0, got {self.timestep}")
        if not self.control_hz > 0:
            raise ValueError(f"physics.control_hz must be > 0, got {self.control_hz}")
        ratio = 1.0 / (self.timestep * self.control_hz)
        if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
            raise ValueError(
                f"physics.control_hz={self.control_hz} must divide 1/timestep={1 / self.timestep:g} into whole substeps"
            )
        for name, (enum, prefix) in _ENUM_SETTINGS.items():
            if not hasattr(enum, prefix + getattr(self, name).upper()):
                raise ValueError(f"physics.{name}={getattr(self, name)!r} is not a MuJoCo {name}")
        if self.impratio < 1:
            raise ValueError(f"physics.impratio must be >= 1, got {self.impratio}")

    @property
    def frame_skip(self) -> int:
        """Physics substeps per control step."""
        return int(round(1.0 / (self.timestep * self.control_hz)))

    def apply(self, opt: mujoco.MjOption) -> None:
        opt.timestep = self.timestep
        for name, (enum, prefix) in _ENUM_SETTINGS.items():
            setattr(opt, name, getattr(enum, prefix + getattr(self, name).upper()))
        opt.impratio = self.impratio
        opt.iterations = self.iterations
        opt.ls_iterations = self.ls_iterations
        opt.noslip_iterations = self.noslip_iterations


@dataclass(frozen=True)
class SceneIndex:
    """Addresses into the compiled model, per agent where it applies."""

    body: np.ndarray  # (A, 15) body ids in SPEC order
    root_qpos: np.ndarray  # (A,) qpos address of each free root (7 numbers)
    root_qvel: np.ndarray  # (A,) qvel address (6 numbers)
    dof_qpos: np.ndarray  # (A, 28)
    dof_qvel: np.ndarray  # (A, 28)
    ctrl: np.ndarray  # (A, 28) actuator ids in DOF order
    body_linvel: np.ndarray  # (A, 15, 3) sensordata indices
    body_angvel: np.ndarray  # (A, 15, 3)
    fall_contact: np.ndarray  # (A, F) sensordata indices of floor-contact "found" counts
    object_contact: np.ndarray  # (A, 11) sensordata indices: min distance of non-grip bodies to the object
    object_body: int
    object_qpos: int
    object_qvel: int
    object_linvel: np.ndarray  # (3,)
    object_angvel: np.ndarray  # (3,)
    target_mocap: int
    object_geoms: np.ndarray  # geom ids of the object's collision primitives
    target_geoms: np.ndarray  # geom ids of the target marker


@dataclass(frozen=True)
class Scene:
    model: mujoco.MjModel
    index: SceneIndex
    asset: ObjectAsset
    num_agents: int
    physics: PhysicsConfig
    qpos0: np.ndarray  # default state (standing humanoids spread out, object at origin)


def humanoid_spec(agent: int, num_agents: int) -> mujoco.MjSpec:
    """The humanoid MJCF for agent ``agent`` of ``num_agents``, with its collision bits set."""
    spec = mujoco.MjSpec.from_file(str(HUMANOID_XML))
    own = 1 << (agent + 1)
    others = sum(1 << (j + 1) for j in range(num_agents) if j != agent)
    for g in spec.geoms:
        # no self-collision inside one humanoid (cheaper, and PD arms cannot tangle);
        # humanoids collide with each other, the floor and the object
        g.contype = own
        g.conaffinity = FLOOR_BIT | others
    return spec


def build_scene(asset: ObjectAsset, num_agents: int = 1, physics: PhysicsConfig | None = None) -> Scene:
    """Compile the world for ``num_agents`` humanoids and ``asset``."""
    if not 1 <= num_agents <= MAX_AGENTS:
        raise ValueError(f"num_agents must be in 1..{MAX_AGENTS}, got {num_agents}")
    physics = physics or PhysicsConfig()
    spec = mujoco.MjSpec()
    spec.modelname = "coohoi_scene"
    physics.apply(spec.option)
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    spec.visual.quality.shadowsize = 2048
    spec.visual.map.shadowclip = 10.0  # smaller values leave shadow acne on the floor (1: near, 6: at 20 m)
    spec.stat.extent = 4.0
    all_bits = FLOOR_BIT | sum(1 << (j + 1) for j in range(num_agents))

    spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX, builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
                     rgb1=[0.55, 0.68, 0.85], rgb2=[0.95, 0.96, 0.98], width=256, height=256)
    tex = spec.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
                           rgb1=[0.82, 0.84, 0.86], rgb2=[0.68, 0.70, 0.73], width=512, height=512)
    mat = spec.add_material(name="grid", texrepeat=[1, 1], texuniform=True, reflectance=0.0)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = tex.name
    floor = spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[60, 60, 0.05], material="grid")
    floor.contype = FLOOR_BIT
    floor.conaffinity = all_bits
    floor.friction = [1.0, 0.005, 0.0001]
    spec.worldbody.add_light(name="sun", pos=[0, 0, 8], dir=[0.2, 0.3, -1],
                            type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, castshadow=True)

    root_z = standing_root_height()
    for i in range(num_agents):
        frame = spec.worldbody.add_frame(pos=[0.0, 1.0 * i, 0.0])
        child = humanoid_spec(i, num_agents)
        spec.attach(child, prefix=f"humanoid_{i}/", frame=frame)

    obj = spec.worldbody.add_body(name="object", pos=[2.0, 0.0, asset.rest_height])
    obj.add_freejoint(name="object_root")
    asset.add_to_body(obj, prefix="object", collide=True, spec=spec)
    for g in obj.geoms:
        g.contype = FLOOR_BIT
        g.conaffinity = all_bits

    target = spec.worldbody.add_body(name="target", mocap=True, pos=[4.0, 0.0, asset.rest_height])
    asset.add_to_body(target, prefix="target", collide=False, spec=spec)
    for g in target.geoms:
        g.rgba = [0.2, 0.85, 0.35, 0.35]

    def vec_sensor(kind: mujoco.mjtSensor, name: str, body: str) -> None:
        spec.add_sensor(name=name, type=kind, objtype=mujoco.mjtObj.mjOBJ_XBODY, objname=body)

    for i in range(num_agents):
        p = f"humanoid_{i}/"
        for b in BODY_NAMES:
            vec_sensor(mujoco.mjtSensor.mjSENS_FRAMELINVEL, f"{p}{b}_linvel", p + b)
            vec_sensor(mujoco.mjtSensor.mjSENS_FRAMEANGVEL, f"{p}{b}_angvel", p + b)
        for b in FALL_CONTACT_BODIES:
            spec.add_sensor(name=f"{p}{b}_floor", type=mujoco.mjtSensor.mjSENS_CONTACT,
                            objtype=mujoco.mjtObj.mjOBJ_BODY, objname=p + b,
                            reftype=mujoco.mjtObj.mjOBJ_GEOM, refname="floor", intprm=[1, 0, 1])  # data=found, no reduction, 1 slot
        # penetration check of reference starts: min signed distance to the object; the hands (and
        # forearms by the wrist) squeeze into it by design, so they have none
        for b in OBJECT_CONTACT_BODIES:
            spec.add_sensor(name=f"{p}{b}_object", type=mujoco.mjtSensor.mjSENS_CONTACT,
                            objtype=mujoco.mjtObj.mjOBJ_BODY, objname=p + b,
                            reftype=mujoco.mjtObj.mjOBJ_BODY, refname="object", intprm=[8, 1, 1])  # dist, mindist
    vec_sensor(mujoco.mjtSensor.mjSENS_FRAMELINVEL, "object_linvel", "object")
    vec_sensor(mujoco.mjtSensor.mjSENS_FRAMEANGVEL, "object_angvel", "object")

    model = spec.compile()
    index = _index(model, num_agents)
    qpos0 = model.qpos0.copy()
    for i in range(num_agents):
        qpos0[index.root_qpos[i] + 2] = root_z
    return Scene(model=model, index=index, asset=asset, num_agents=num_agents, physics=physics, qpos0=qpos0)


def _index(m: mujoco.MjModel, num_agents: int) -> SceneIndex:
    def sens(name: str) -> np.ndarray:
        s = m.sensor(name)
        return np.arange(s.adr[0], s.adr[0] + s.dim[0])

    bodies, rq, rv, dq, dv, ctrl, lin, ang, fall, objc = [], [], [], [], [], [], [], [], [], []
    for i in range(num_agents):
        p = f"humanoid_{i}/"
        bodies.append([m.body(p + b).id for b in BODY_NAMES])
        root = m.joint(p + "root")
        rq.append(root.qposadr[0])
        rv.append(root.dofadr[0])
        dq.append([m.joint(p + n).qposadr[0] for n in DOF_NAMES])
        dv.append([m.joint(p + n).dofadr[0] for n in DOF_NAMES])
        ctrl.append([m.actuator(p + n).id for n in DOF_NAMES])
        lin.append([sens(f"{p}{b}_linvel") for b in BODY_NAMES])
        ang.append([sens(f"{p}{b}_angvel") for b in BODY_NAMES])
        fall.append([m.sensor(f"{p}{b}_floor").adr[0] for b in FALL_CONTACT_BODIES])
        objc.append([m.sensor(f"{p}{b}_object").adr[0] for b in OBJECT_CONTACT_BODIES])
    oj = m.joint("object_root")
    obj_body = m.body("object").id
    tgt_body = m.body("target").id
    return SceneIndex(
        body=np.array(bodies), root_qpos=np.array(rq), root_qvel=np.array(rv), dof_qpos=np.array(dq),
        dof_qvel=np.array(dv), ctrl=np.array(ctrl), body_linvel=np.array(lin), body_angvel=np.array(ang),
        fall_contact=np.array(fall), object_contact=np.array(objc), object_body=obj_body, object_qpos=int(oj.qposadr[0]),
        object_qvel=int(oj.dofadr[0]), object_linvel=sens("object_linvel"), object_angvel=sens("object_angvel"),
        target_mocap=int(m.body_mocapid[tgt_body]),
        object_geoms=np.flatnonzero(m.geom_bodyid == obj_body), target_geoms=np.flatnonzero(m.geom_bodyid == tgt_body),
    )
