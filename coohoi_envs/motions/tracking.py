"""PD tracking of a clip in simulation (physics-feasibility check, SPEC §8)."""

from __future__ import annotations

import mujoco
import numpy as np

from ..humanoid import HUMANOID_XML
from .clip import MotionClip
from .kinematics import finite_difference_qvel


def tracking_model(timestep: float = 1.0 / 120.0) -> mujoco.MjModel:
    """Humanoid + floor plane with the SPEC §1 physics settings."""
    spec = mujoco.MjSpec.from_file(str(HUMANOID_XML))
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[50, 50, 0.1],
                            rgba=[0.8, 0.8, 0.8, 1])
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10
    return spec.compile()


def track_clip(clip: MotionClip, duration: float | None = None, model: mujoco.MjModel | None = None,
               head_min: float = 1.0, max_root_error: float = 0.5) -> dict:
    """Start at the clip's first frame (with its velocities), drive the PD actuators with the clip's
    joint angles (held per frame, zero-order at the clip rate), root unassisted.

    Returns {"upright_time": seconds until the head first drops below ``head_min`` (or the full
    duration), "following_time": seconds until the head drops or the root first strays more than
    ``max_root_error`` m (xy) from the clip's root — upright *and* going where the clip goes,
    "head_z": per-step head heights, "root_xy_error": per-step root xy distance from the clip}.
    """
    m = model or tracking_model()
    d = mujoco.MjData(m)
    q = clip.qpos()
    v = finite_difference_qvel(q, clip.fps)
    d.qpos[:] = q[0]
    d.qvel[:] = v[0]
    mujoco.mj_forward(m, d)
    head = m.body("head").id
    duration = clip.duration if duration is None else duration
    n = int(round(duration / m.opt.timestep))
    heads, errors = np.empty(n), np.empty(n)
    upright = following = duration
    for i in range(n):
        t = i * m.opt.timestep
        f = min(int(t * clip.fps + 1e-9), clip.num_frames - 1)
        d.ctrl[:] = clip.dof_pos[f]
        mujoco.mj_step(m, d)
        heads[i] = d.xpos[head, 2]
        g = min(int((t + m.opt.timestep) * clip.fps + 1e-9), clip.num_frames - 1)  # the clip at the step's end
        errors[i] = np.linalg.norm(d.qpos[:2] - q[g, :2])
        if heads[i] < head_min and upright == duration:
            upright = (i + 1) * m.opt.timestep
        if (heads[i] < head_min or errors[i] > max_root_error) and following == duration:
            following = (i + 1) * m.opt.timestep
    return {"upright_time": upright, "following_time": following, "head_z": heads, "root_xy_error": errors}
