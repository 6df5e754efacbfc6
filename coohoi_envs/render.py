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


class WorldRenderer:
    """Renders world ``world`` of a core: humanoids, object and target marker, tracked by a camera."""

    def __init__(self, core, width: int = 480, height: int = 480, world: int = 0) -> None:
        self.core = core
        self.world = world
        # a private model the batch writes this world's per-world fields (object size) into
        self.model = core.batch.get_model(world)
        self.data = core.batch.get_data(world)
        self.renderer = mujoco.Renderer(self.model, height=height, width=width)
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.elevation = -22.0
        self.camera.azimuth = 135.0
        self._viewer = None
        self._warned = False

    def _sync(self) -> None:
        b = self.core.batch
        b.get_model(self.world, model=self.model)
        b.get_data(self.world, data=self.data)
        mujoco.mj_forward(self.model, self.data)

    def _aim(self) -> None:
        """Look at the middle of the humanoids and the object, far enough to keep them all in view."""
        ix = self.core.idx
        pts = np.concatenate((self.data.xpos[ix.body[:, 0]], self.data.xpos[[ix.object_body]]), axis=0)
        centre = 0.5 * (pts.min(axis=0) + pts.max(axis=0)) * np.array([1, 1, 0]) + np.array([0, 0, 0.7])
        radius = float(np.max(np.linalg.norm((pts - centre)[:, :2], axis=1))) + 1.0  # + a body's reach
        half_fov = np.radians(self.model.vis.global_.fovy) / 2
        self.camera.lookat[:] = centre
        self.camera.distance = float(np.clip(radius / np.tan(half_fov) + 1.0, 3.5, 80.0))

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


