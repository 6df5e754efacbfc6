"""Offscreen and on-screen rendering of one world of a ``CarryCore``."""

from __future__ import annotations

import os
import sys
import warnings

import mujoco
import numpy as np


def has_display() -> bool:
    """Whether an on-screen window can open (on Linux, GLFW aborts the process without one)."""
    if sys.platform.startswith("linux"):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


ELEVATION = -15.0  # degrees: low enough that standing humanoids keep their height in the frame
MARGIN = 0.08  # share of the half-frame left free around the framed boxes
MIN_DISTANCE = 2.5  # m from the look-at point (the camera never enters the scene)
MIN_DEPTH = 1.0  # m: every framed point at least this far in front of the camera
CANDIDATE_AZIMUTHS = 24  # views tried per frame, every 15 degrees
KEEP = 0.8  # the previous view stays unless another shows the humanoids 25 % larger
_CORNERS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=np.float64)


def geom_box_corners(data: "mujoco.MjData", model: "mujoco.MjModel", geoms: np.ndarray) -> np.ndarray:
    """(8·G, 3) world corners of the geoms' bounding boxes (``geom_aabb``: centre and half-size in the geom frame)."""
    aabb = model.geom_aabb[geoms]  # (G, 6)
    local = aabb[:, None, :3] + _CORNERS[None] * aabb[:, None, 3:]  # (G, 8, 3)
    mats = data.geom_xmat[geoms].reshape(-1, 3, 3)
    return (np.einsum("gij,gkj->gki", mats, local) + data.geom_xpos[geoms][:, None]).reshape(-1, 3)


def camera_basis(azimuth: float, elevation: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(forward, right, up) unit vectors of a MuJoCo free camera at ``azimuth``/``elevation`` degrees."""
    az, el = np.radians(azimuth), np.radians(elevation)
    forward = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    right = np.array([np.sin(az), -np.cos(az), 0.0])
    return forward, right, np.cross(right, forward)


def choose_azimuth(points: np.ndarray, agents: np.ndarray, fovy: float, aspect: float, previous: float,
                   elevation: float = ELEVATION, candidates: int = CANDIDATE_AZIMUTHS, keep: float = KEEP) -> float:
    """The azimuth (degrees) whose fitted view (``fit_camera``: every point framed) shows the
    humanoids largest: the most projected area, sum of 1 / depth² over ``agents`` (pelvis
    positions). Perspective lets a view from behind an agent magnify it while the far object and
    target still fit. ``previous`` stays while it scores within ``keep`` of the best (no jitter)."""
    def score(az: float) -> float:
        lookat, distance = fit_camera(points, fovy, aspect, az, elevation)
        forward = camera_basis(az, elevation)[0]
        depth = (agents - (lookat - distance * forward)) @ forward
        return float(np.sum(1.0 / np.maximum(depth, 0.1) ** 2))

    azimuths = np.arange(candidates) * (360.0 / candidates)
    scores = np.array([score(a) for a in azimuths])
    best = float(azimuths[int(np.argmax(scores))])
    return previous if score(previous) >= keep * scores.max() else best


def fit_camera(points: np.ndarray, fovy: float, aspect: float, azimuth: float, elevation: float = ELEVATION,
               margin: float = MARGIN, min_distance: float = MIN_DISTANCE) -> tuple[np.ndarray, float]:
    """(lookat, distance) of a free camera at ``azimuth``/``elevation`` that holds every point in
    view (perspective, both the vertical ``fovy`` and the horizontal field of ``aspect`` = W/H),
    with ``margin`` of each half-frame left free, centred on the points' projection."""
    forward, right, up = camera_basis(azimuth, elevation)
    ty = np.tan(np.radians(fovy) / 2) * (1.0 - margin)
    tx = ty * aspect
    lookat = 0.5 * (points.min(axis=0) + points.max(axis=0))

    def fit(lookat: np.ndarray) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        rel = points - lookat
        x, y, z = rel @ right, rel @ up, rel @ forward
        d = max(min_distance, np.max(np.abs(x) / tx - z), np.max(np.abs(y) / ty - z), np.max(MIN_DEPTH - z))
        return float(d), x, y, z

    for _ in range(8):  # fit the distance, centre the projection on the frame, repeat; end on a fit
        distance, x, y, z = fit(lookat)
        depth = distance + z
        u, v = x / depth, y / depth  # tangent-plane coordinates of each point
        du, dv = 0.5 * (u.min() + u.max()), 0.5 * (v.min() + v.max())
        if abs(du) < 1e-3 * tx and abs(dv) < 1e-3 * ty:
            break
        lookat = lookat + distance * (du * right + dv * up)
    else:
        distance = fit(lookat)[0]
    return lookat, distance


class WorldRenderer:
    """Renders world ``world`` of a core: humanoids, object and target marker, with a tracking camera
    fitted per frame to the bounding boxes of all three (``fit_camera``)."""

    def __init__(self, core, width: int = 480, height: int = 480, world: int = 0) -> None:
        self.core = core
        self.world = world
        # a private model the batch writes this world's per-world fields (object size) into
        self.model = core.batch.get_model(world)
        self.data = core.batch.get_data(world)
        self.width, self.height = width, height
        self.renderer = mujoco.Renderer(self.model, height=height, width=width)
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.elevation = ELEVATION
        self.camera.azimuth = 135.0
        ix = core.idx
        self.humanoid_geoms = np.flatnonzero(np.isin(self.model.geom_bodyid, ix.body.reshape(-1)))
        self._framed = np.concatenate((self.humanoid_geoms, ix.object_geoms, ix.target_geoms))
        self._viewer = None
        self._warned = False

    def _sync(self) -> None:
        b = self.core.batch
        b.get_model(self.world, model=self.model)
        b.get_data(self.world, data=self.data)
        mujoco.mj_forward(self.model, self.data)

    def _aim(self) -> None:
        """Fit the camera to the humanoids', the object's and the target marker's boxes."""
        pts = geom_box_corners(self.data, self.model, self._framed)
        fovy, aspect = float(self.model.vis.global_.fovy), self.width / self.height
        agents = self.data.xpos[self.core.idx.body[:, 0]]
        self.camera.azimuth = choose_azimuth(pts, agents, fovy, aspect, float(self.camera.azimuth),
                                             float(self.camera.elevation))
        lookat, distance = fit_camera(pts, fovy, aspect, float(self.camera.azimuth), float(self.camera.elevation))
        self.camera.lookat[:] = lookat
        self.camera.distance = distance
        self.model.vis.map.zfar = max(50.0, 3.0 * distance / max(self.model.stat.extent, 1e-6))

    def humanoid_mask(self) -> np.ndarray:
        """(H, W) bool: pixels showing a humanoid geom in the current frame (segmentation render)."""
        self._sync()
        self._aim()
        self.renderer.enable_segmentation_rendering()
        try:
            self.renderer.update_scene(self.data, camera=self.camera)
            seg = self.renderer.render()
        finally:
            self.renderer.disable_segmentation_rendering()
        ids, types = seg[..., 0], seg[..., 1]
        return (types == int(mujoco.mjtObj.mjOBJ_GEOM)) & np.isin(ids, self.humanoid_geoms)

    def rgb(self) -> np.ndarray:
        """An (H, W, 3) uint8 frame."""
        self._sync()
        self._aim()
        self.renderer.update_scene(self.data, camera=self.camera)
        return self.renderer.render().copy()

    def show(self) -> None:
        """Open or refresh an interactive viewer; warns and does nothing without a display."""
        if not has_display():
            if not self._warned:
                warnings.warn("render_mode='human' needs a display (DISPLAY is unset); nothing is shown")
                self._warned = True
            return
        import mujoco.viewer  # imported lazily: it needs a GL context with a window

        self._sync()
        if self._viewer is None:
            self._viewer = mujoco.viewer.launch_passive(self.model, self.data)
        self._viewer.sync()

    def close(self) -> None:
        self.renderer.close()
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None


