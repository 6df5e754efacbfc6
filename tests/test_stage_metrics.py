"""Stage metrics (SPEC §6) on hand-made episodes whose stages are known: the pure update
function, and the same through the core and the Gymnasium vector env's info."""

import gymnasium as gym
import numpy as np
import pytest

import coohoi_envs  # noqa: F401
from coohoi_envs.terms import reference_terms
from coohoi_envs.terms import stage_metrics
from coohoi_envs.config import START_TYPES, CarryConfig
from coohoi_envs.core import REASONS, CarryCore
from coohoi_envs.humanoid import action_map
from coohoi_envs.terms.stage_metrics import STAGES, StageLimits, StageState, update

LIM = StageLimits.for_control(1.0 / 30.0)
FAR = dict(stand_distance=5.0, root_speed=1.0, grip_distance=1.0, bottom=0.0, distance=4.0, success=False)


def _run(steps, num_agents=1, start=4.0, **per_step):
    """Feed ``steps`` steps; a value in ``per_step`` is a constant or a list over the steps."""
    st = StageState.zeros(1, num_agents)
    st.reset(np.array([0]), np.array([start]))
    history = []
    for t in range(steps):
        v = {k: (per_step.get(k, FAR[k])) for k in FAR}
        v = {k: (x[t] if isinstance(x, list) else x) for k, x in v.items()}
        agent = lambda x: np.broadcast_to(np.asarray(x, float), (1, num_agents))  # noqa: E731
        flags = update(st, LIM, np.array([per_step.get("fell", [False] * steps)[t]]), agent(v["stand_distance"]),
                       agent(v["root_speed"]), agent(v["grip_distance"]), np.array([v["bottom"]]),
                       np.array([v["distance"]]), np.array([v["success"]]))
        history.append(dict(zip(STAGES, flags[0].copy())))
    return history


def test_limits_at_30_hz():
    assert (LIM.reach_steps, LIM.grip_steps, LIM.lift_steps) == (15, 15, 30)
    with pytest.raises(ValueError, match="dt"):
        StageLimits.for_control(0.0)


def test_reached_needs_half_a_second_at_the_stand_point_and_still():
    h = _run(20, stand_distance=0.25, root_speed=0.1)
    assert not h[13]["reached"] and h[14]["reached"] and h[-1]["reached"]  # the 15th step: 0.5 s
    assert not _run(20, stand_distance=0.35, root_speed=0.1)[-1]["reached"]  # too far
    assert not _run(20, stand_distance=0.1, root_speed=0.25)[-1]["reached"]  # walking through
    # a break restarts the count: 10 steps, a step away, 10 steps: never 15 in a row
    broken = [0.1] * 10 + [0.5] + [0.1] * 10
    assert not _run(21, stand_distance=broken, root_speed=0.0)[-1]["reached"]
    # once reached it stays reached when the agent walks on
    assert _run(30, stand_distance=[0.1] * 15 + [3.0] * 15, root_speed=0.0)[-1]["reached"]


def test_gripped_lifted_halfway_fell_success():
    h = _run(20, grip_distance=0.08)
    assert not h[13]["gripped"] and h[14]["gripped"]
    assert not _run(20, grip_distance=0.12)[-1]["gripped"]
    h = _run(40, bottom=0.06)
    assert not h[28]["lifted"] and h[29]["lifted"]  # 1 s
    assert not _run(40, bottom=0.04)[-1]["lifted"]  # below SPEC §5's 0.05 m
    h = _run(3, start=4.0, distance=[2.5, 2.0, 3.0])
    assert [x["halfway"] for x in h] == [False, True, True]  # sticky
    h = _run(3, success=[False, True, False])
    assert [x["success"] for x in h] == [False, True, False]  # success is the step's (at the end)
    assert _run(2, fell=[True, False])[-1]["fell"]


def test_cooperative_world_reaches_when_every_agent_has():
    st = StageState.zeros(2, 2)
    st.reset(np.arange(2), np.array([4.0, 4.0]))
    d = np.array([[0.1, 3.0], [0.1, 0.1]])  # world 0: one agent at its stand point; world 1: both
    for _ in range(15):
        flags = update(st, LIM, np.zeros(2, bool), d, np.zeros((2, 2)), np.ones((2, 2)), np.zeros(2),
                       np.full(2, 4.0), np.zeros(2, bool))
    assert list(flags[:, 1]) == [False, True]
    st.reset(np.array([1]), np.array([3.0]))  # only the reset world starts over
    assert not st.flags[1].any() and st.reach_run[0, 0] == 15 and st.start_distance[1] == 3.0


# ---------------------------------------------------------------------------- through the env
def _hold_pose(core):
    """Hold-the-start-pose actions (PD targets at the current joint angles)."""
    return action_map().actions(core._qpos[:, core.idx.dof_qpos])


def _standing_core(n=3):
    core = CarryCore(CarryConfig(size_scale=(1.0, 1.0), mass=(3.0, 3.0), agent_distance=(2.0, 2.0),
                                 target_distance=(3.0, 3.0)), num_worlds=n, seed=0)
    core.reset()
    return core


def test_env_lifted_by_a_teleported_box_and_not_by_a_resting_one():
    core = _standing_core()
    ix, o = core.idx, core.idx.object_qpos
    rest = core.pool.rest_height[0] * core.scale
    hold = _hold_pose(core)
    flags = []
    for _ in range(35):
        core._qpos[0, o + 2] = rest[0] + 0.2  # world 0: the box held up 0.2 m (teleported every step)
        core._qvel[0, ix.object_qvel : ix.object_qvel + 6] = 0.0
        core.batch.forward()
        res = core.step(hold)
        assert not res.terminated.any()
        flags.append(core.stage_flags.copy())
    lifted = STAGES.index("lifted")
    assert res.bottom[0] > 0.15 and not flags[27][0, lifted] and flags[-1][0, lifted]
    assert not flags[-1][1:, lifted].any()  # the resting boxes


@pytest.mark.parametrize("drop_termination", [True, False])
def test_drop_termination_ends_a_lifted_box_set_down_away_from_its_target(drop_termination):
    """World 0's box is held up for 35 steps (lifted by SPEC §6), then let fall: with
    ``drop_termination`` its episode ends as "drop"; world 1's does the same over its target (near:
    a put-down, not a drop), world 2's box never leaves the floor."""
    core = CarryCore(CarryConfig(size_scale=(1.0, 1.0), mass=(3.0, 3.0), agent_distance=(2.0, 2.0),
                                 target_distance=(3.0, 3.0), drop_termination=drop_termination), num_worlds=3, seed=0)
    core.reset()
    ix, o = core.idx, core.idx.object_qpos
    rest = core.pool.rest_height[0] * core.scale
    core.target_pos[1, :2] = core._qpos[1, o:o + 2]
    hold, reasons = _hold_pose(core), []
    for t in range(50):
        if t < 35:
            core._qpos[:2, o + 2] = rest[:2] + 0.2
            core._qvel[:2, ix.object_qvel: ix.object_qvel + 6] = 0.0
            core.batch.forward()
        res = core.step(hold)
        reasons.append([REASONS[r] for r in res.reason])
        if res.terminated[0]:
            break
    assert core.stage_flags[1, STAGES.index("lifted")] and res.bottom[1] < 0.05
    assert all(r[1] == r[2] == "" for r in reasons)
    assert reasons[-1][0] == ("drop" if drop_termination else "") and res.terminated[0] == drop_termination
    assert all(r[0] == "" for r in reasons[:-1])


def test_dropped_is_down_again_away_from_the_target():
    from coohoi_envs.terms.terminations import dropped

    obj, far, over = np.zeros((3, 3)), np.full((3, 3), 2.0), np.zeros((3, 3))
    assert dropped(np.array([True, True, False]), np.array([False, True, False]), obj, far).tolist() == [True, False, False]
    assert not dropped(np.array([True]), np.array([False]), obj[:1], over[:1]).any()


def test_env_reached_at_the_stand_point_and_gripped_with_hands_at_the_grip_points():
    core = _standing_core()
    ix = core.idx
    stand = reference_terms.kinematics(core, slice(None)).handle[3][:, 0]  # (B, 3)
    r = ix.root_qpos[0]
    core._qpos[0, r : r + 2] = stand[0, :2]  # world 0: the root put at its stand point
    core.batch.forward()
    # world 1: its grip points moved onto its (still) hands, in the object frame
    hands = core._xpos[1][ix.body[0, [8, 5]]]
    R = core._xmat[1, ix.object_body].reshape(3, 3)
    core._grip[1, 0] = (hands - core._xpos[1, ix.object_body]) @ R
    hold = _hold_pose(core)
    for t in range(20):
        res = core.step(hold)
        assert not res.terminated.any()
        if t == 12:
            assert not core.stage_flags[:, 1:3].any()  # under 0.5 s: neither yet
    f = core.stage_flags
    assert f[0, STAGES.index("reached")] and not f[1:, STAGES.index("reached")].any()
    assert f[1, STAGES.index("gripped")] and not f[[0, 2], STAGES.index("gripped")].any()


def test_vector_env_info_carries_the_episode_stages_at_done():
    env = gym.make_vec("CooHOI-Carry-v0", num_envs=2, agent_distance=(2.0, 2.0), target_distance=(2.0, 2.0))
    _, info = env.reset(seed=0)
    core = env.unwrapped.core
    assert set(stage_metrics.INFO_KEYS) <= set(info) and list(info["start_type"]) == [START_TYPES.index("default")] * 2
    ix, o = core.idx, core.idx.object_qpos
    start = core._xpos[:, ix.object_body].copy()
    # world 0: the box slid (resting) to within half the start distance of its target
    core._qpos[0, o : o + 2] = 0.4 * start[0, :2] + 0.6 * core.target_pos[0, :2]
    core.batch.forward()
    _, _, _, _, info = env.step(_hold_pose(core)[:, 0])
    assert info["stage_halfway"][0] and not info["stage_halfway"][1]
    # world 0 then falls (root sunk: head below 0.3 m); its final info holds the stages it reached
    r = ix.root_qpos[0]
    core._qpos[0, r + 2] = -0.4
    core.batch.forward()
    _, _, term, _, info = env.step(_hold_pose(core)[:, 0])
    assert term[0] and info["_final_info"][0]
    final = info["final_info"]
    assert final["stage_fell"][0] and final["stage_halfway"][0] and not final["stage_fell"][1]
    assert not core.stage_flags[0].any()  # the new episode starts with no stages
    env.close()


def test_single_env_info_has_stages_and_start_type():
    env = gym.make("CooHOI-Carry-v0")
    _, info = env.reset(seed=1)
    assert info["start_type"] == 0 and all(info[k] is False for k in stage_metrics.INFO_KEYS)
    _, _, _, _, info = env.step(env.action_space.sample())
    assert set(stage_metrics.INFO_KEYS) <= set(info)
    env.close()


def test_leaning_is_a_body_pressed_into_the_resting_box_before_any_grip():
    from coohoi_envs.terms.terminations import leaning

    gap = np.array([[[-0.002, 0.0, 0.0]], [[0.0, 0.0, 0.0]], [[-0.002, 0.0, 0.0]], [[-0.002, 0.0, 0.0]],
                    [[-0.002, 0.0, 0.0]]])  # (B, A=1, 3): pelvis, torso, head
    gripped = np.array([False, False, True, False, False])
    hand = np.array([[0.3], [0.3], [0.3], [0.05], [0.3]])  # farther hand to its grip point
    bottom = np.array([0.0, 0.0, 0.0, 0.0, 0.2])
    # pressed and nothing else; not pressed; gripped earlier; hands at the grip; box lifted
    assert leaning(gap, gripped, hand, bottom).tolist() == [True, False, False, False, False]
    two = np.concatenate([np.zeros((1, 1, 3)), gap[:1]], axis=1)  # one of two agents leans
    assert leaning(two, np.array([False]), np.array([[0.3, 0.3]]), np.array([0.0])).tolist() == [True]


@pytest.mark.parametrize("lean_termination, lean_starts, ends", [(True, None, True), (False, None, False),
                                                                 (True, ("grip", "stand_point"), True),
                                                                 (True, ("default", "walking"), False)])
def test_lean_termination_ends_a_humanoid_resting_on_the_box(lean_termination, lean_starts, ends):
    """Two stand-point starts (pre-grasp crouch, hands open beside the faces); world 0's humanoid is
    moved 0.44 m on, its pelvis into the box: with ``lean_termination`` that episode ends as "lean"
    at its first step (no grace steps here: the contact pushes it out within two), world 1's goes on;
    ``lean_starts`` without stand_point spares it."""
    more = {} if lean_starts is None else {"lean_starts": lean_starts}
    core = CarryCore(CarryConfig(start_mix={"stand_point": 1.0}, layout="aligned", handle="facing", size_scale=(1.0, 1.0),
                                 mass=(10.0, 10.0), termination_grace_steps=0, lean_termination=lean_termination,
                                 **more),
                     num_worlds=2, seed=0)
    core.reset()
    ix = core.idx
    r = ix.root_qpos[0]
    yaw = np.arctan2(*(core._xpos[0, ix.object_body, :2] - core._qpos[0, r:r + 2])[::-1])
    core._qpos[0, r:r + 2] += 0.44 * np.array([np.cos(yaw), np.sin(yaw)])
    core.batch.forward()
    assert core._sensor[0, core.lean_sensors[0]].min() < -0.01 and core._sensor[1, core.lean_sensors[0]].min() == 0.0
    res = core.step(_hold_pose(core))
    assert [REASONS[c] for c in res.reason] == ["lean" if ends else "", ""]
    assert res.terminated.tolist() == [ends, False]


def test_lean_bodies_choose_the_watched_sensors():
    """``lean_bodies`` picks lean_termination's sensors: the default pelvis, torso and head, or, say,
    the upper arms too (a single name is a tuple of one)."""
    from coohoi_envs.scene import LEAN_BODIES

    arms = ("pelvis", "torso", "head", "right_upper_arm", "left_upper_arm")
    for bodies in (LEAN_BODIES, arms, "right_thigh"):
        core = CarryCore(CarryConfig(lean_bodies=bodies), num_worlds=1, seed=0)
        names = (bodies,) if isinstance(bodies, str) else bodies
        watched = [core.model.sensor(int(np.flatnonzero(core.model.sensor_adr == a)[0])).name
                   for a in core.lean_sensors[0]]
        assert watched == [f"humanoid_0/{b}_object" for b in names]
