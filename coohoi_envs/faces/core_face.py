"""What every face hands straight to its batched core (``self.core``, a ``CarryCore``)."""

from __future__ import annotations

from typing import Mapping, Optional


class CoreFace:
    """Mixin: the curriculum knobs and the observation layout, passed through to ``self.core``."""

    def set_start_mix(self, mix: Mapping[str, float]) -> None:
        """Start mix {start type: probability} of every reset from now on (``CarryCore.set_start_mix``)."""
        self.core.set_start_mix(mix)

    def set_holding_target_scale(self, scale: float) -> None:
        """Holding starts' target at ``scale`` of its drawn distance from now on
        (``CarryCore.set_holding_target_scale``)."""
        self.core.set_holding_target_scale(scale)

    def set_approach_scale(self, scale: float) -> None:
        """Default starts' agent at ``scale`` of its drawn distance beyond the spawn clearance from
        now on (``CarryCore.set_approach_scale``)."""
        self.core.set_approach_scale(scale)

    def _setup_rendering(self) -> None:
        """Render settings from the config, the frame rate from the core's control period; the
        renderer itself is made on the first ``render()``."""
        self.metadata = dict(self.metadata, render_fps=round(1.0 / self.core.dt))
        self.render_mode = self.config.render_mode
        self._renderer = None  # a rendering.render.WorldRenderer once made

    def _restart(self, seed: Optional[int]):
        """New episodes in every world (the core's RNG reseeded first if ``seed`` is given); their
        first ``StepResult``."""
        if seed is not None:
            self.core.seed(seed)
        self.core.reset()
        return self.core.compute()

    @property
    def obs_layout(self):
        """Named slices of each agent's observation (SPEC §4)."""
        return self.core.obs_layout


__all__ = ["CoreFace"]
