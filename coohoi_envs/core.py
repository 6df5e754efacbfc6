"""The one batched physics core: B worlds × A humanoids carrying one object each.

Every face (Gymnasium env, vector env, PettingZoo env, TorchRL env) is a thin adapter over
``CarryCore``. The core steps all worlds in one ``mujoco.batch.Batch`` call, reads the state
through live bound arrays and computes observations, rewards and terminations with the pure
functions of ``observations``, ``rewards`` and ``terminations`` — no per-world Python loop.
"""

from __future__ import annotations

from dataclasses import asdict
from typing import Optional

import mujoco
import mujoco.batch
import numpy as np

from .terms import observations as obs_terms
from .terms import fused_terms, stage_metrics, terminations
from .config import START_TYPES, CarryConfig, check_approach_scale, check_holding_target_scale, start_probabilities
from .cpus import usable_cpu_count
from .humanoid import NUM_DOF, action_map, standing_root_height
from .objects import OBJECT_CATEGORIES, ObjectPool, make_object
from .objects.world_params import ObjectWorldParams
from .starts.resets import EpisodeDraw, bring_closer, sample_episode
from .rotations import quat_from_yaw
from .scene import OBJECT_CONTACT_BODIES, build_scene
from .starts.builders import START_BUILDERS, check_mix_supported, hand_clearance
from .starts import world_writes
from .starts.walk_end import WalkEndBuffer, record_walk_ends
from .step_result import REASONS, TERM_NAMES, StepResult  # noqa: F401  (re-exported: core.REASONS, ...)

_LIFTED = stage_metrics.STAGES.index("lifted")
_REACHED = stage_metrics.STAGES.index("reached")
_GRIPPED = stage_metrics.STAGES.index("gripped")

START_RETRIES = 3  # redraws of a start rejected for penetration before it becomes a default start
MAX_START_PENETRATION = 0.01  # m, non-grip humanoid bodies into the object at a reference start


def _object_pool(cfg: CarryConfig) -> ObjectPool:
    """The config's object as a pool: one asset, or the category default plus random variants."""
    if cfg.dimension_variants > 1:
        if not isinstance(cfg.object, str):
            raise ValueError(f"dimension_variants={cfg.dimension_variants} needs a category name as object, "
                             f"got {cfg.object!r}")
        return ObjectPool.sample(OBJECT_CATEGORIES[cfg.object], cfg.dimension_variants, cfg.variant_seed)
    return ObjectPool.from_assets([make_object(cfg.object)])


class CarryCore:
    """B independent carry worlds stepped together."""

    def __init__(
        self,
        config: CarryConfig,
        num_worlds: int = 1,
        nthread: Optional[int] = None,
        seed: Optional[int] = None,
        motion_library=None,
    ) -> None:
        if not isinstance(num_worlds, int) or num_worlds < 1:
            raise ValueError(f"num_worlds must be a positive int, got {num_worlds!r}")
        self.cfg = config
        self.B = num_worlds
        self.A = config.num_agents
        self.pool = _object_pool(config)
        self.asset = self.pool.assets[0]
        from .objects.mesh import mesh_at_fixed_scale

        # MuJoCo cannot rescale a compiled mesh per world: a mesh object gets one scale baked in
        self.pool, self.cfg = mesh_at_fixed_scale(self.pool, config)
        config = self.cfg
        self.asset = self.pool.assets[0]
        self.scene = build_scene(self.asset, self.A, config.physics)
        self.model = self.scene.model
        self.idx = self.scene.index
        # (A, k) sensordata indices of lean_termination's bodies, columns of idx.object_contact
        self.lean_sensors = self.idx.object_contact[:, [OBJECT_CONTACT_BODIES.index(b) for b in config.lean_bodies]]
        self._lean_starts = np.isin(np.arange(len(START_TYPES)), [START_TYPES.index(n) for n in config.lean_starts])
        self.frame_skip = config.physics.frame_skip
        self.dt = config.physics.timestep * self.frame_skip
        self.motions = motion_library
        if nthread is None:
            # the cores this process may use (taskset/cgroups), not the machine's
            nthread = 1 if num_worlds < 8 else min(2, usable_cpu_count())
        self.batch = mujoco.batch.Batch(self.model, num_worlds, nthread=nthread, persistent=True)
        b = self.batch
        self._qpos, self._qvel, self._ctrl = b.bind("qpos"), b.bind("qvel"), b.bind("ctrl")
        self._mocap_pos, self._mocap_quat = b.bind("mocap_pos"), b.bind("mocap_quat")
        self._xpos, self._xquat, self._sensor = b.bind("xpos"), b.bind("xquat"), b.bind("sensordata")
        self._xmat = b.bind("xmat")
        # MuJoCo's reset state (mj_resetData's integration state): an episode start writes it into
        # its worlds' rows, one numpy copy, where Batch.reset is one more call into the physics'
        # thread pool per step with resets (faulted worlds still get MuJoCo's whole reset, in step)
        b.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)
        self._reset_state = b.state[0].copy()
        self._amap = action_map()
        self._root_z = standing_root_height()

        # per-world model fields: object dimensions (pool variant), scale and mass, and the constants
        # MuJoCo derives from them; the target marker's geoms mirror the object's
        self._object_params = ObjectWorldParams(b, self.model, self.pool, self.idx.object_body,
                                                np.concatenate((self.idx.object_geoms, self.idx.target_geoms)))
        if len(self.asset.handles) < 1:
            raise ValueError(f"object {self.asset.name!r} has no handles")

        B, A = self.B, self.A
        self.scale = np.ones(B)
        self.variant = np.zeros(B, dtype=np.int64)
        self._h_center, self._h_half, self._h_mat = np.zeros((B, A, 3)), np.ones((B, A, 3)), np.tile(np.eye(3), (B, A, 1, 1))
        self._o_center, self._o_half = np.zeros((B, A, 3)), np.ones((B, A, 3))  # the observed handle boxes
        self.mass = np.full(B, self.asset.mass)
        self.handle = np.zeros((B, A), dtype=np.int64)
        self.target_pos = np.zeros((B, 3))
        self.target_quat = np.tile([1.0, 0, 0, 0], (B, 1))
        self.steps = np.zeros(B, dtype=np.int64)
        self.start_type = np.zeros(B, dtype=np.int8)  # per world, a code into config.START_TYPES
        self._warnings = np.zeros(B, dtype=np.int64)
        # the humanoid states in which recent walks reached the stand point: walk_end starts replay them
        self.walk_ends = WalkEndBuffer(config.walk_end_capacity, 7 + self.idx.dof_qpos.shape[1],
                                       6 + self.idx.dof_qvel.shape[1])
        self._walks = np.isin(np.arange(len(START_TYPES)), [START_TYPES.index("default"), START_TYPES.index("walking")])
        self.seed(seed)
        self.set_start_mix(dict(zip(START_TYPES, config.start_probabilities())))
        self.holding_target_scale = config.holding_target_scale
        self.approach_scale = config.approach_scale
        self.obs_dim = obs_terms.HUMANOID_STATE_DIM + obs_terms.TASK_DIM + int(config.observe_mass)
        self.obs_layout = obs_terms.observation_layout(config.observe_mass)
        self._all_worlds = np.arange(B)
        ix = self.idx
        self._bbox_center = np.stack([a.bbox_center for a in self.pool.assets])  # (variants, 3), object frame
        self._grip = np.zeros((B, A, 2, 3))  # each agent's grip points, object frame, scaled
        self._bbox_c, self._bbox_e = np.zeros((B, 3)), np.ones((B, 3))  # each world's bounding box, scaled
        # the compiled start writes' bundles (starts/world_writes.py)
        self._pose_layout = world_writes.PoseLayout(
            qpos0=self.scene.qpos0.astype(np.float64), root_qpos=np.asarray(ix.root_qpos, dtype=np.int64),
            root_z=float(self._root_z), object_qpos=int(ix.object_qpos), object_qvel=int(ix.object_qvel),
            target_mocap=int(ix.target_mocap))
        self._sim_rows = world_writes.SimRows(qpos=self._qpos, qvel=self._qvel, ctrl=self._ctrl,
                                              mocap_pos=self._mocap_pos, mocap_quat=self._mocap_quat)
        pool = self.pool
        self._handle_source = world_writes.HandleSource(
            handle_center=pool.handle_center, handle_half=pool.handle_half, handle_mat=pool.handle_mat,
            grip_points=pool.grip_points, bbox_center=self._bbox_center, half_extents=pool.half_extents)
        self._handle_cache = world_writes.HandleCache(
            variant=self.variant, handle=self.handle, scale=self.scale, h_center=self._h_center, h_half=self._h_half,
            h_mat=self._h_mat, o_center=self._o_center, o_half=self._o_half, grip=self._grip, bbox_c=self._bbox_c,
            bbox_e=self._bbox_e)
        self._sim = fused_terms.SimState(xpos=self._xpos, xmat=self._xmat, xquat=self._xquat, sensor=self._sensor,
                                         qpos=self._qpos, qvel=self._qvel)
        self._sim_index = fused_terms.SimIndex(
            body=ix.body, linvel=ix.body_linvel, angvel=ix.body_angvel, fall_contact=ix.fall_contact,
            dof_qpos=ix.dof_qpos, dof_qvel=ix.dof_qvel, obj_body=int(ix.object_body), obj_linvel=ix.object_linvel,
            obj_angvel=ix.object_angvel)
        self._settings = fused_terms.pack_config(config)
        # SPEC §6 stage metrics: per-world running counters and flags, reset with each episode
        self.stages = stage_metrics.StageState.zeros(B, A)
        self._stage_limits = stage_metrics.StageLimits.for_control(self.dt, config.lift_threshold)

    # ------------------------------------------------------------------ resets
    def seed(self, seed: Optional[int]) -> None:
        self.rng = np.random.default_rng(seed)
        self._noise_rng = np.random.default_rng(None if seed is None else seed + 1)
        # near_target_share's, near_approach_share's and put_down starts' draws: their own stream, so the episodes drawn
        # (poses, boxes) are the same whatever the share, and a put_down start's pose is the lift start's
        self.near_rng = np.random.default_rng(None if seed is None else seed + 2)
        self._draws: Optional[EpisodeDraw] = None  # pre-sampled episode draws, used from _draw_next on
        self._draw_next = 0

    def _take_draws(self, n: int) -> EpisodeDraw:
        """The next ``n`` episode draws. They are sampled in blocks of at least 2·B: resets come a
        few worlds at a time, and sampling is per-call overhead, not per-draw work."""
        if self._draws is None or self._draw_next + n > self._draws.scale.shape[0]:
            self._draws = sample_episode(self.cfg, self.asset, max(n, 2 * self.B, 64), self.rng)
            self._draw_next = 0
        d = self._draws.take(slice(self._draw_next, self._draw_next + n))
        self._draw_next += n
        return d

    def set_start_mix(self, mix) -> None:
        """Change the start mix ``{start type: probability}`` (START_TYPES names, summing to 1) for
        every reset from now on (a curriculum: approach → lift → carry); running episodes go on."""
        probs = np.array(start_probabilities(mix))
        needs_library = probs[1:].any()  # every start but "default" reads the motion library
        if needs_library and self.motions is None:
            self.motions = self._load_library()
        check_mix_supported(self, probs, mix)
        self._start_probs = probs

    def set_holding_target_scale(self, scale: float) -> None:
        """Put the target of every holding start from now on at ``scale`` ∈ (0, 1] of its drawn
        offset from the box (a carry curriculum: short carries first); running episodes go on."""
        self.holding_target_scale = check_holding_target_scale(scale)

    def set_approach_scale(self, scale: float) -> None:
        """Put the agent of every default start from now on at ``scale`` ∈ (0, 1] of its drawn
        distance beyond the spawn clearance (an approach curriculum); running episodes go on."""
        self.approach_scale = check_approach_scale(scale, self.A)

    @property
    def start_mix(self) -> dict:
        """The start mix in use: {start type: probability} (non-zero entries)."""
        return {name: float(p) for name, p in zip(START_TYPES, self._start_probs) if p > 0}

    def _load_library(self):
        from .motions import library_of

        return library_of(self.cfg.motion_set)

    def _start_types(self, n: int) -> np.ndarray:
        """(n,) start-type codes of a reset, drawn from the start mix (no draw for a single type)."""
        p = self._start_probs
        if np.count_nonzero(p) == 1:
            return np.full(n, int(np.flatnonzero(p)[0]), dtype=np.int8)
        cdf = np.cumsum(p)
        return np.minimum(np.searchsorted(cdf / cdf[-1], self.rng.random(n), side="right"), len(p) - 1).astype(np.int8)

    def reset(self, ids: Optional[np.ndarray] = None, draw: Optional[EpisodeDraw] = None,
              reference: bool = True, _types: Optional[np.ndarray] = None, _tries: int = 0) -> None:
        """Start new episodes in worlds ``ids`` (all by default), from ``draw`` or a fresh sample.

        Each world's start type is drawn from the start mix (``start_mix`` / ``set_start_mix``)
        and recorded in ``start_type``. ``reference=False`` forces default starts (used to redo a
        start that put a body inside the object). A rejected start is redrawn (another frame) with
        its type up to START_RETRIES times, then started by default.
        """
        ids = np.arange(self.B) if ids is None else np.asarray(ids, dtype=np.int64)
        if ids.size == 0:
            return
        n = ids.size
        d = draw or self._take_draws(n)
        pool = self.pool
        variant = self.rng.integers(0, pool.size, n) if pool.size > 1 else np.zeros(n, dtype=np.int64)
        if pool.size > 1:  # resting heights of this reset's variants
            d.object_pos[:, 2] = d.target_pos[:, 2] = pool.rest_height[variant] * d.scale
        if _types is not None:
            types = np.asarray(_types, dtype=np.int8)
        else:
            types = self._start_types(n) if reference else np.zeros(n, dtype=np.int8)
        walks = np.flatnonzero(types == START_TYPES.index("default"))
        share = self.cfg.near_approach_share
        if share > 0 and walks.size:  # a training aid: some default starts a step from the box
            near = self.near_rng.random(walks.size) < share
            bring_closer(d, walks[near], self.asset, self.cfg.near_approach_scale)
            walks = walks[~near]
        bring_closer(d, walks, self.asset, self.approach_scale)
        starts = []  # (code, Start) of the worlds not starting by default
        present = np.bincount(types, minlength=len(START_TYPES))  # one pass, not one per start type
        for code, build in self._START_BUILDERS.items():
            if present[code]:
                starts.append((code, build(self, d, np.flatnonzero(types == code))))
        self.batch.state[ids] = self._reset_state
        self._object_params.write(ids, variant, d.scale, d.mass)
        self.variant[ids] = variant
        self.scale[ids], self.mass[ids], self.handle[ids] = d.scale, d.mass, d.handle
        self.target_pos[ids], self.target_quat[ids] = d.target_pos, d.target_quat
        self._cache_handles(ids)
        self.steps[ids] = 0
        self.start_type[ids] = types

        ix = self.idx
        pose = world_writes.StartPose(agent_pos=d.agent_pos, agent_quat=quat_from_yaw(d.agent_yaw),
                                      object_pos=d.object_pos, object_quat=d.object_quat, target_pos=d.target_pos,
                                      target_quat=d.target_quat)
        world_writes.place_worlds(ids, self._pose_layout, pose, self._sim_rows)
        for _, st in starts:  # clip frames: pose, velocity, and PD targets at that pose
            w = ids[st.rows]
            for a in range(self.A):
                r, v = ix.root_qpos[a], ix.root_qvel[a]
                self._qpos[w, r : r + 7] = st.qpos[:, a, :7]
                self._qpos[w[:, None], ix.dof_qpos[a]] = st.qpos[:, a, 7:]
                self._qvel[w, v : v + 6] = st.qvel[:, a, :6]
                self._qvel[w[:, None], ix.dof_qvel[a]] = st.qvel[:, a, 6:]
                self._ctrl[w[:, None], ix.ctrl[a]] = st.qpos[:, a, 7:]
            if st.object_rows.size:
                ov = ix.object_qvel
                self._qvel[w[st.object_rows], ov : ov + 6] = st.object_qvel
        # positions and velocities (observations, contact sensors): the next step computes the
        # accelerations from its own controls, so mj_forward's would be discarded (same trajectory)
        self.batch.forward(ids, stage=mujoco.mjtStage.mjSTAGE_VEL)
        self._warnings[ids] = self._warning_totals()[ids]
        self.stages.reset(ids, np.linalg.norm(self._xpos[ids, ix.object_body] - self.target_pos[ids], axis=1))
        bad = [st.rows[self._rejected_starts(code, ids[st.rows])] for code, st in starts]
        bad = np.sort(np.concatenate(bad)) if bad else np.zeros(0, dtype=np.int64)  # the batch wants sorted ids
        if bad.size:
            retry = _tries < START_RETRIES
            self.reset(ids[bad], reference=retry, _types=types[bad] if retry else None, _tries=_tries + 1)

    def _rejected_starts(self, code: int, worlds: np.ndarray) -> np.ndarray:
        """Positions into ``worlds`` whose start put a forearm, knee or other non-grip body inside
        the object (a library frame's limb may), or a stand-point start's hand into it."""
        ix = self.idx
        depth = self._sensor[worlds][:, ix.object_contact.reshape(-1)].min(axis=1)
        bad = depth < -MAX_START_PENETRATION
        if code == START_TYPES.index("stand_point"):
            bad |= self._hand_clearance(worlds) < 0.0
        return np.flatnonzero(bad)

    def _hand_clearance(self, worlds: np.ndarray) -> np.ndarray:
        """(k,) smallest distance of a hand sphere's surface outside the object's bounding box (m)."""
        return hand_clearance(self, worlds)

    _START_BUILDERS = START_BUILDERS  # start-type code → builder of those rows' Start (starts.py)

    def _cache_handles(self, ids: np.ndarray) -> None:
        """Per-episode handle boxes (object frame, scaled) and their world geometry at the target."""
        world_writes.cache_handles(np.asarray(ids, dtype=np.int64), self._handle_source, self._handle_cache)
        if self.cfg.whole_object_obs:  # the observed "handle box" is the object's whole bounding box
            pool, v, sc = self.pool, self.variant[ids][:, None], self.scale[ids][:, None, None]
            hmat = self._h_mat[ids]
            bbox_c, bbox_e = self._bbox_center[v] * sc, pool.half_extents[v] * sc
            half = np.abs(np.swapaxes(hmat, -1, -2)) @ bbox_e[..., None]
            self._o_center[ids], self._o_half[ids] = np.broadcast_to(bbox_c, hmat.shape[:-1]), half[..., 0]

    # ------------------------------------------------------------------ stepping
    def check_actions(self, actions: np.ndarray) -> np.ndarray:
        a = np.asarray(actions)
        if a.shape != (self.B, self.A, NUM_DOF):
            raise ValueError(f"action shape {a.shape} != expected {(self.B, self.A, NUM_DOF)}")
        if not np.issubdtype(a.dtype, np.floating) and not np.issubdtype(a.dtype, np.integer):
            raise ValueError(f"action dtype {a.dtype} is not numeric")
        if not np.all(np.isfinite(a)):
            bad = np.argwhere(~np.isfinite(a))[0]
            raise ValueError(f"action contains NaN/inf (first at index {tuple(bad)}: {a[tuple(bad)]})")
        return a

    def step(self, actions: np.ndarray) -> StepResult:
        """Apply actions (B, A, 28) in [-1, 1] for one control step; physics faults reset their world."""
        a = np.clip(self.check_actions(actions), -1.0, 1.0)
        targets = self._amap.offset + self._amap.scale * a  # (B, A, 28)
        self._ctrl[:, self.idx.ctrl.reshape(-1)] = targets.reshape(self.B, -1)
        failed = np.zeros(self.B, dtype=bool)
        try:
            self.batch.step(nstep=self.frame_skip, stage=mujoco.mjtStage.mjSTAGE_VEL)
        except mujoco.batch.SimulationError as err:
            failed[np.asarray(err.args[0] if err.args else [], dtype=np.int64)] = True
        totals = self._warning_totals()
        failed |= totals > self._warnings
        failed |= ~np.isfinite(self._qpos).all(axis=1) | ~np.isfinite(self._qvel).all(axis=1)
        if self.cfg.fault_object_speed > 0:  # an ejected object (CarryConfig.fault_object_speed)
            v = self._qvel[:, self.idx.object_qvel : self.idx.object_qvel + 3]  # free joint: world-frame linear
            failed |= np.einsum("bi,bi->b", v, v) > self.cfg.fault_object_speed ** 2
        self._warnings = totals
        self.steps += 1
        if failed.any():  # MuJoCo's whole reset first: a fault may leave more than the state amiss
            bad = np.flatnonzero(failed)
            self.batch.reset(bad, stage=mujoco.mjtStage.mjSTAGE_NONE)
            self.reset(bad)
        res = self.compute()
        res.truncated |= failed
        res.reason[failed] = REASONS.index("physics")
        res.terminated &= ~failed
        was_reached = self.stages.flags[:, _REACHED].copy() if self.A == 1 else None
        stage_metrics.update(self.stages, self._stage_limits, res.terminated & (res.reason == REASONS.index("fall")),
                             res.stand_distance, res.root_speed, res.grip_distance, res.bottom, res.distance,
                             res.success)
        if self.cfg.lean_termination:  # before the walk ends are kept: a lean is no walk end to replay
            self._end_leans(res, failed)
        if self.A == 1:  # a walk's end: kept for walk_end starts
            ended = self.stages.flags[:, _REACHED] & ~was_reached & self._walks[self.start_type] & ~res.terminated
            if ended.any():
                record_walk_ends(self, np.flatnonzero(ended))
        if self.cfg.drop_termination:
            self._end_drops(res, failed)
        return res

    def _end_leans(self, res: StepResult, failed: np.ndarray) -> None:
        """``lean_termination``: end the episodes whose humanoid rests one of ``lean_bodies`` on the
        object before gripping it (after the grace steps, as falls), in episodes of ``lean_starts``' types."""
        lean = terminations.leaning(self._sensor[:, self.lean_sensors], self.stages.flags[:, _GRIPPED],
                                    res.grip_distance, res.bottom, self._stage_limits.grip_radius,
                                    self.cfg.lift_threshold)
        lean &= ~res.terminated & ~failed & (self.steps >= self.cfg.termination_grace_steps) & self._lean_starts[self.start_type]
        res.terminated |= lean
        res.reason[lean] = REASONS.index("lean")

    def _end_drops(self, res: StepResult, failed: np.ndarray) -> None:
        """``drop_termination``: end the episodes whose object, lifted for SPEC §6's second, is
        down again away from its target (after the grace steps, as falls)."""
        drop = terminations.dropped(self.stages.flags[:, _LIFTED], res.bottom >= self.cfg.lift_threshold,
                                    self._xpos[:, self.idx.object_body], self.target_pos, self.cfg.near_radius)
        drop &= ~res.terminated & ~failed & (self.steps >= self.cfg.termination_grace_steps)
        res.terminated |= drop
        res.reason[drop] = REASONS.index("drop")

    def dof_pos(self) -> np.ndarray:
        """(B, A, 28) every humanoid's joint angles now (a copy)."""
        return self._qpos[:, self.idx.dof_qpos]

    @property
    def stage_flags(self) -> np.ndarray:
        """(B, 6) bool, the running stage flags of each world's episode (``stage_metrics.STAGES``)."""
        return self.stages.flags

    def _warning_totals(self) -> np.ndarray:
        return self.batch.warning[..., 1].sum(axis=1).astype(np.int64)

    # ------------------------------------------------------------------ observation & reward
    def compute(self, ids: Optional[np.ndarray] = None, rewards: bool = True) -> StepResult:
        """Observations, rewards and terminations of the current state of worlds ``ids`` (all).

        ``rewards=False`` skips reward and termination terms (zeros): for worlds just reset,
        whose first observation is all that is needed. One compiled pass (``fused_terms``);
        ``reference_terms.compute_reference(core)`` is the same from the numpy term functions.
        """
        worlds = self._all_worlds if ids is None else np.asarray(ids, dtype=np.int64)
        n, A = worlds.size, self.A
        res = StepResult(
            obs=np.empty((n, A, self.obs_dim), np.float32), reward=np.zeros((n, A), np.float32),
            terms={}, terminated=np.zeros(n, bool), truncated=np.zeros(n, bool), reason=np.zeros(n, np.int8),
            success=np.zeros(n, bool), distance=np.empty(n), amp_obs=np.empty((n, A, obs_terms.AMP_FEATURE_DIM), np.float32),
            bottom=np.empty(n), stand_distance=np.empty((n, A)), root_speed=np.empty((n, A)),
            grip_distance=np.empty((n, A)),
        )
        terms = np.zeros((len(TERM_NAMES), n, A))
        episode = fused_terms.Episode(
            h_center=self._h_center, h_half=self._h_half, h_mat=self._h_mat, o_center=self._o_center,
            o_half=self._o_half, grip=self._grip, bbox_center=self._bbox_c, bbox_half=self._bbox_e,
            target_pos=self.target_pos, target_quat=self.target_quat, mass=self.mass, steps=self.steps,
        )
        out = fused_terms.Outputs(
            obs=res.obs, amp=res.amp_obs, terms=terms, reward=res.reward, terminated=res.terminated,
            reason=res.reason, truncated=res.truncated, success=res.success, distance=res.distance,
            bottom=res.bottom, stand_distance=res.stand_distance, root_speed=res.root_speed,
            grip_distance=res.grip_distance,
        )
        fused_terms.carry_terms(worlds, self._sim, self._sim_index, episode, self._settings, rewards, out)
        res.terms = dict(zip(TERM_NAMES, terms))
        if self.cfg.obs_noise_std > 0:
            task = slice(obs_terms.HUMANOID_STATE_DIM, obs_terms.HUMANOID_STATE_DIM + obs_terms.TASK_DIM)
            res.obs[..., task] += self._noise_rng.normal(0.0, self.cfg.obs_noise_std, (n, A, obs_terms.TASK_DIM))
        return res

    # ------------------------------------------------------------------ snapshots
    _BATCH_STATE = ("time", "qpos", "qvel", "act", "qacc_warmstart", "ctrl", "qfrc_applied", "xfrc_applied",
                    "eq_active", "mocap_pos", "mocap_quat", "userdata", "plugin_state", "history")
    _EPISODE_ARRAYS = ("scale", "mass", "variant", "handle", "target_pos", "target_quat", "steps", "start_type")

    def get_state(self) -> dict:
        """Everything needed to continue bit for bit: integration state of every world (MuJoCo's
        mjSTATE_INTEGRATION fields, warm start included), per-world model fields, episode draws,
        the pre-sampled draws still to come and the generators' states. Numpy arrays and plain
        Python only."""
        return {
            "batch": {f: self.batch.bind(f).copy() for f in self._BATCH_STATE},
            "arrays": {k: getattr(self, k).copy() for k in self._EPISODE_ARRAYS},
            "model": {f: v.copy() for f in sorted(mujoco.batch.MODEL_FIELDS)
                      if (v := self.batch.expanded(f)) is not None},
            "draws": {} if self._draws is None else asdict(self._draws),  # copies the arrays
            "draw_next": np.array([self._draw_next]),
            "rng": self.rng.bit_generator.state,
            "noise_rng": self._noise_rng.bit_generator.state,
            "near_rng": self.near_rng.bit_generator.state,
            "stages": self.stages.as_dict(),
            "walk_ends": dict(zip(("qpos", "qvel"), self.walk_ends.entries())),
        }

    def set_state(self, state: dict) -> None:
        """Restore ``get_state()`` into a core built with the same config and number of worlds."""
        for f, v in state["batch"].items():
            self.batch.bind(f)[...] = np.asarray(v)
        for k in self._EPISODE_ARRAYS:
            if k in state["arrays"]:  # start_type is absent from snapshots older than it
                getattr(self, k)[...] = np.asarray(state["arrays"][k])
        for f, v in state["model"].items():  # per-world object geometry and mass, then constants
            self.batch.expand(f)[...] = np.asarray(v)
        if self._object_params.restore_needs_set_const(state["model"]):  # snapshots from before the laws
            self.batch.set_const()
        self.rng.bit_generator.state = state["rng"]
        self._noise_rng.bit_generator.state = state["noise_rng"]
        if "near_rng" in state:  # absent from snapshots older than near_target_share
            self.near_rng.bit_generator.state = state["near_rng"]
        draws = state.get("draws")  # absent from snapshots older than the pre-sampled draws
        self._draws = EpisodeDraw(**{k: np.array(v) for k, v in draws.items()}) if draws else None
        self._draw_next = int(np.asarray(state.get("draw_next", [0]))[0])
        for k, v in state.get("stages", {}).items():  # absent from snapshots older than the stage metrics
            getattr(self.stages, k)[...] = np.asarray(v)
        if "walk_ends" in state:  # absent from snapshots older than session 36: the ring refills
            self.walk_ends.load(state["walk_ends"]["qpos"], state["walk_ends"]["qvel"])
        self._cache_handles(np.arange(self.B))
        self.batch.forward()
        self._warnings = self._warning_totals()

    def global_state(self, obs: np.ndarray) -> np.ndarray:
        """Centralised-critic state (B, A·D): all agents' observations in agent order (SPEC §4)."""
        return obs.reshape(self.B, -1)
