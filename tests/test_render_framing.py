"""Every render frames the humanoids, the object and the target, with the humanoids large enough
to see (issue 16 part 5): a segmentation-render pixel check at the default 2–20 m distances."""

import gymnasium as gym
import imageio
import mujoco
import numpy as np
import pytest

import coohoi_envs  # noqa: F401
from coohoi_envs import cli
from coohoi_envs.coop_carry_v0 import parallel_env
from coohoi_envs.rendering.render import WorldRenderer, camera_basis, fit_camera

# The humanoids must cover >= 0.25 % of a 480x480 frame (>= 576 px: a figure about 50 px tall).
# The camera before this check (framing only the agents and the object, from a fixed azimuth)
# gave 0.09 % (single) and 0.04 % (coop) at 20 m agent and target distances (seed 0, measured).
MIN_HUMANOID_SHARE = 0.0025

MAKERS = {
    "single": lambda **kw: gym.make("CooHOI-Carry-v0", **kw).unwrapped,
    "coop": lambda **kw: parallel_env(**kw),
}
DISTANCES = {"default": {}, "near": dict(agent_distance=(2.0, 2.0), target_distance=(2.0, 2.0)),
             "far": dict(agent_distance=(20.0, 20.0), target_distance=(20.0, 20.0))}


def _masks(r: WorldRenderer) -> dict:
    r._sync()
    r._aim()
    r.renderer.enable_segmentation_rendering()
    r.renderer.update_scene(r.data, camera=r.camera)
    seg = r.renderer.render().copy()
    r.renderer.disable_segmentation_rendering()
    geom = seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)
    ix = r.core.idx
    body = r.model.geom_bodyid
    out = {f"agent{a}": geom & np.isin(seg[..., 0], np.flatnonzero(np.isin(body, ix.body[a])))
           for a in range(r.core.A)}
    out["object"] = geom & np.isin(seg[..., 0], ix.object_geoms)
    out["target"] = geom & np.isin(seg[..., 0], ix.target_geoms)
    return out


@pytest.mark.parametrize("kind", sorted(MAKERS))
@pytest.mark.parametrize("dist", sorted(DISTANCES))
def test_humanoids_object_and_target_are_framed_and_visible(kind, dist):
    env = MAKERS[kind](**DISTANCES[dist])
    env.reset(seed=0)
    r = WorldRenderer(env.core, 480, 480)
    for seed in range(3):
        env.reset(seed=seed)
        m = _masks(r)
        for name, mask in m.items():
            assert mask.any(), f"{kind}/{dist} seed {seed}: {name} not in the frame"
        share = sum(m[f"agent{a}"].mean() for a in range(env.core.A))
        assert share >= MIN_HUMANOID_SHARE, f"{kind}/{dist} seed {seed}: humanoids cover {100 * share:.3f} %"
    assert r.humanoid_mask().sum() == sum(m[f"agent{a}"].sum() for a in range(env.core.A))
    r.close()
    env.close()


def test_fit_camera_keeps_every_point_inside_the_frame():
    rng = np.random.default_rng(0)
    for _ in range(20):
        pts = rng.uniform(-20, 20, (30, 3)) * np.array([1, 1, 0.05]) + np.array([0, 0, 0.8])
        az, el, fovy, aspect = rng.uniform(0, 360), -15.0, 45.0, 4 / 3
        lookat, d = fit_camera(pts, fovy, aspect, az, el, margin=0.0)
        f, r, u = camera_basis(az, el)
        rel = pts - (lookat - d * f)
        depth = rel @ f
        assert (depth > 0).all()
        ty = np.tan(np.radians(fovy) / 2)
        assert np.all(np.abs(rel @ r) / depth <= ty * aspect + 1e-9)
        assert np.all(np.abs(rel @ u) / depth <= ty + 1e-9)
        # tight: some point touches an edge of the frame
        assert max(np.max(np.abs(rel @ r) / depth) / (ty * aspect), np.max(np.abs(rel @ u) / depth) / ty) > 0.999


@pytest.mark.parametrize("env_id", ["coohoi/coop_carry_v0", "coohoi/coop_carry-v0", "CooHOI-Carry-v0"])
def test_render_frame_accepts_gymnasium_and_pettingzoo_ids(tmp_path, env_id, capsys):
    out = tmp_path / "frame.png"
    assert cli.main(["render", "frame", "--env", env_id, "--out", str(out), "--width", "96", "--height", "72"]) == 0
    img = imageio.v2.imread(out)
    assert img.shape == (72, 96, 3) and img.std() > 5
