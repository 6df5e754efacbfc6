"""Walk-end starts (coohoi_envs.starts.walk_end): recorded where walks reach the stand point, replayed."""

import numpy as np
import pytest

from coohoi_envs.config import PRESETS, START_TYPES, CarryConfig
from coohoi_envs.core import CarryCore
from coohoi_envs.rotations import quat_from_yaw, quat_to_mat, yaw_of
from coohoi_envs.scripted.episodes import hold_start_pose
from coohoi_envs.starts.walk_end import WalkEndBuffer, handle_face, record_walk_ends, world_faces
from coohoi_envs.terms.stage_metrics import STAGES

REACHED = STAGES.index("reached")
EASY = dict(PRESETS["easy_aligned"])


def _states(rng, k):
    q = rng.normal(size=(k, 35))
    q[:, 3:7] = quat_from_yaw(rng.uniform(-np.pi, np.pi, k))
    return q, rng.normal(size=(k, 34))


class _InOrder:
    """An rng stand-in whose draws pick the buffer's entries in order."""

    def integers(self, lo, hi, n):
        return np.arange(n) % hi


def test_buffer_puts_a_state_back_at_its_own_face_and_moves_it_with_another():
    rng = np.random.default_rng(0)
    buf = WalkEndBuffer(8, 35, 34)
    q, v = _states(rng, 5)
    face, heading = rng.normal(size=(5, 2)), rng.uniform(-3, 3, 5)
    buf.add(q, v, face, heading)
    q2, v2 = buf.draw(_InOrder(), face, heading)
    np.testing.assert_allclose(q2, q, atol=1e-12)
    np.testing.assert_allclose(v2, v, atol=1e-12)
    # at a face turned by 90 degrees and moved, the root turns and moves with it; joints are kept
    q3, v3 = buf.draw(_InOrder(), face + 1.0, heading + np.pi / 2)
    off, off3 = q[:, :2] - face, q3[:, :2] - (face + 1.0)
    np.testing.assert_allclose(off3, np.stack((-off[:, 1], off[:, 0]), axis=1), atol=1e-12)
    np.testing.assert_allclose(np.angle(np.exp(1j * (yaw_of(q3[:, 3:7]) - yaw_of(q[:, 3:7])))), np.pi / 2, atol=1e-9)
    np.testing.assert_allclose(v3[:, :2], np.stack((-v[:, 1], v[:, 0]), axis=1), atol=1e-12)
    np.testing.assert_array_equal(q3[:, 7:], q[:, 7:])
    np.testing.assert_array_equal(v3[:, 2:], v[:, 2:])


def test_buffer_keeps_the_latest_capacity_states():
    rng = np.random.default_rng(1)
    buf = WalkEndBuffer(4, 35, 34)
    with pytest.raises(ValueError, match="no walk"):
        buf.draw(rng, np.zeros((1, 2)), np.zeros(1))
    q, v = _states(rng, 6)
    zero = np.zeros((6, 2)), np.zeros(6)
    buf.add(q[:3], v[:3], zero[0][:3], zero[1][:3])
    buf.add(q[3:], v[3:], zero[0][3:], zero[1][3:])
    assert (buf.size, buf.added) == (4, 6)
    kept = {tuple(np.round(r, 9)) for r in buf.qpos}
    assert kept == {tuple(np.round(r, 9)) for r in q[2:]}  # the oldest two were overwritten


def test_buffer_entries_load_back_into_a_buffer_of_any_capacity():
    rng = np.random.default_rng(2)
    buf = WalkEndBuffer(4, 35, 34)
    q, v = _states(rng, 6)
    buf.add(q, v, np.zeros((6, 2)), np.zeros(6))
    eq, ev = buf.entries()
    np.testing.assert_array_equal(eq, q[2:])  # oldest first, the two overwritten ones gone
    np.testing.assert_array_equal(ev, v[2:])
    twin = WalkEndBuffer(4, 35, 34)
    twin.load(eq, ev)
    more_q, more_v = _states(rng, 1)  # the next write replaces the oldest in both
    for b in (buf, twin):
        b.add(more_q, more_v, np.zeros((1, 2)), np.zeros(1))
    np.testing.assert_array_equal(buf.entries()[0], twin.entries()[0])
    small = WalkEndBuffer(2, 35, 34)
    small.load(eq, ev)
    np.testing.assert_array_equal(small.entries()[0], q[4:])  # the latest that fit
    empty = WalkEndBuffer(3, 35, 34)
    empty.load(*WalkEndBuffer(3, 35, 34).entries())
    assert empty.size == 0
    with pytest.raises(ValueError, match="do not fit"):
        WalkEndBuffer(3, 36, 34).load(eq, ev)


def test_core_snapshots_keep_the_walk_end_ring():
    """get_state / set_state carry the ring, so a resumed run's walk_end starts replay the same walks."""
    cfg = CarryConfig(**dict(EASY, start_mix={"walk_end": 1.0}))
    core = CarryCore(cfg, num_worlds=4, seed=4)
    core.reset()  # an empty ring: stand-point starts
    record_walk_ends(core, np.arange(4))
    state = core.get_state()
    twin = CarryCore(cfg, num_worlds=4, seed=9)
    twin.reset()
    twin.set_state(state)
    np.testing.assert_array_equal(twin.walk_ends.entries()[0], core.walk_ends.entries()[0])
    core.reset()
    twin.reset()
    np.testing.assert_array_equal(twin._qpos, core._qpos)  # the same walk-end starts drawn
    old = {k: v for k, v in state.items() if k != "walk_ends"}  # a snapshot from before the ring was kept
    fresh = CarryCore(cfg, num_worlds=4, seed=9)
    fresh.set_state(old)
    assert fresh.walk_ends.size == 0


def test_handle_face_is_the_outer_face_centre_facing_the_object():
    yaw = np.array([0.0, 0.7, -2.0])
    mat = quat_to_mat(quat_from_yaw(yaw))
    obj = np.array([[1.0, 2.0], [0.0, 0.0], [-1.0, 3.0]])
    center = np.tile([-0.1, 0.0, 0.05], (3, 1))  # a handle box 0.1 m behind the centre, depth 0.15
    face, heading = handle_face(obj, mat, center, np.full(3, 0.15), np.tile(np.eye(3), (3, 1, 1)))
    np.testing.assert_allclose(heading, yaw, atol=1e-12)
    back = np.stack((np.cos(yaw), np.sin(yaw)), axis=1)
    np.testing.assert_allclose(face, obj - 0.25 * back, atol=1e-12)


def test_empty_buffer_starts_as_a_stand_point_start():
    a = CarryCore(CarryConfig(**dict(EASY, start_mix={"stand_point": 1.0})), num_worlds=8, seed=3)
    b = CarryCore(CarryConfig(**dict(EASY, start_mix={"walk_end": 1.0})), num_worlds=8, seed=3)
    a.reset(), b.reset()
    assert b.walk_ends.size == 0 and np.all(b.start_type == START_TYPES.index("walk_end"))
    np.testing.assert_array_equal(a._qpos, b._qpos)


def test_a_walk_that_reaches_the_stand_point_is_recorded_and_replayed_at_a_new_handle():
    core = CarryCore(CarryConfig(**dict(EASY, start_mix={"stand_point": 1.0})), num_worlds=6, seed=4)
    core.reset()
    core.start_type[:] = START_TYPES.index("default")  # count these as walks that just arrived
    act = hold_start_pose()
    steps = 0
    while not core.stage_flags[:, REACHED].all() and steps < 40:
        core.step(act(None, core).reshape(core.B, 1, -1))
        steps += 1
    assert core.stage_flags[:, REACHED].all()
    assert core.walk_ends.size == core.walk_ends.added == core.B  # each world once, when it reached
    other = CarryCore(CarryConfig(**dict(EASY, start_mix={"stand_point": 1.0})), num_worlds=4, seed=5)
    other.reset()
    record_walk_ends(other, np.arange(4))  # not walks: only the step's rule filters by start type
    assert other.walk_ends.size == 4
    # replayed into another core: each start is a recorded state at its own world's face
    core.walk_ends.draw, buf = (lambda rng, face, heading: WalkEndBuffer.draw(buf, _InOrder(), face, heading)), core.walk_ends
    core.set_start_mix({"walk_end": 1.0})
    core.reset()
    # a replay into a larger box than its own may put a knee inside it: redrawn, then a default start
    rows = np.flatnonzero(core.start_type == START_TYPES.index("walk_end"))
    assert rows.size >= core.B // 2
    assert np.all(core.start_type[core.start_type != START_TYPES.index("walk_end")] == START_TYPES.index("default"))
    face, heading = world_faces(core, rows)
    c, s = np.cos(heading), np.sin(heading)
    rel = core._qpos[rows, :2] - face
    local = np.stack((c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1]), axis=1)
    dofs = core._qpos[rows][:, core.idx.dof_qpos[0]]
    entry = np.argmin(np.abs(dofs[:, None] - buf.qpos[None, :buf.size, 7:]).max(axis=2), axis=1)
    np.testing.assert_allclose(dofs, buf.qpos[entry, 7:], atol=1e-12)  # each a recorded state
    np.testing.assert_allclose(local, buf.qpos[entry, :2], atol=1e-9)  # at its own world's face
    np.testing.assert_allclose(core._ctrl[rows][:, core.idx.ctrl[0]], dofs, atol=1e-12)  # PD at the pose
    assert np.all(core._sensor[rows][:, core.idx.object_contact.reshape(-1)].min(axis=1) > -0.01)


def test_walk_end_starts_are_single_agent_and_capacity_is_checked():
    with pytest.raises(ValueError, match="walk_end_capacity"):
        CarryConfig(walk_end_capacity=0)
    with pytest.raises(ValueError, match="walk_end"):
        CarryCore(CarryConfig(num_agents=2, object="long_box", start_mix={"walk_end": 1.0}), num_worlds=2)


def test_walk_end_blend_moves_replays_towards_the_reach_in_start_at_the_clip_spot():
    """walk_end_blend (lo, hi): a replayed walk end moved that share of the way to the pick-up clip's
    reach-in first frame at the same handle: 1 is that frame (root 0.35 m behind the face, facing
    it, at rest), 0.5 half way in every joint; (0, 0), the default and the evaluation's, the replay."""
    from coohoi_envs.motions import library_of
    from coohoi_envs.motions.kinematics import lowest_foot_height
    from coohoi_envs.starts.builders import clip_frame_at_box, reach_frames

    source = CarryCore(CarryConfig(**dict(EASY, start_mix={"stand_point": 1.0})), num_worlds=8, seed=4)
    source.reset()
    source._qvel[:, source.idx.dof_qvel[0]] = 0.3  # recorded states keep velocities; the blend scales them
    record_walk_ends(source, np.arange(8))
    lib = library_of(source.cfg.motion_set)
    first = reach_frames(lib)[0]
    clip_dofs = lib.qpos[first, 7:]
    behind_clip = clip_frame_at_box(lib, [first])[3][0]
    got = {}
    for alpha in (0.0, 0.5, 1.0):
        core = CarryCore(CarryConfig(**dict(EASY, start_mix={"walk_end": 1.0}, walk_end_blend=(alpha, alpha))),
                         num_worlds=8, seed=9)
        core.walk_ends = source.walk_ends
        core.reset()
        rows = np.flatnonzero(core.start_type == START_TYPES.index("walk_end"))
        assert rows.size == core.B
        face, heading = world_faces(core, rows)
        rel = core._qpos[rows, :2] - face
        along = np.cos(heading) * rel[:, 0] + np.sin(heading) * rel[:, 1]
        got[alpha] = (core._qpos[rows][:, core.idx.dof_qpos[0]], along, yaw_of(core._qpos[rows, 3:7]) - heading,
                      np.abs(core._qvel[rows][:, core.idx.dof_qvel[0]]).max(),
                      np.concatenate((core._qpos[rows, core.idx.root_qpos[0]:core.idx.root_qpos[0] + 7],
                                      core._qpos[rows][:, core.idx.dof_qpos[0]]), axis=1))
    recorded = source.walk_ends.qpos[:, 7:]
    entry = np.argmin(np.abs(got[0.0][0][:, None] - recorded[None]).max(axis=2), axis=1)
    np.testing.assert_allclose(got[0.0][0], recorded[entry], atol=1e-12)
    np.testing.assert_allclose(got[1.0][0], np.broadcast_to(clip_dofs, got[1.0][0].shape), atol=1e-12)
    np.testing.assert_allclose(got[1.0][1], -behind_clip, atol=1e-9)  # on the clip's spot, behind the face
    np.testing.assert_allclose(np.angle(np.exp(1j * got[1.0][2])), 0.0, atol=1e-6)  # facing the handle
    assert got[1.0][3] == 0.0 and got[0.0][3] == pytest.approx(0.3) and got[0.5][3] == pytest.approx(0.15)
    # half way: a different draw of recorded states, so each joint lies half way to the clip's
    entry = np.argmin(np.abs(2 * got[0.5][0][:, None] - clip_dofs - recorded[None]).max(axis=2), axis=1)
    np.testing.assert_allclose(got[0.5][0], 0.5 * (recorded[entry] + clip_dofs), atol=1e-9)
    # the feet stay on the floor: the lower foot half way between the two ends' (the recorded
    # stand-point crouch and the clip's first frame both stand on it), where the linear blend sinks
    # it 4.4 cm
    ends = [lowest_foot_height(source.walk_ends.qpos[:source.walk_ends.size]),  # heights: frame-free
            lowest_foot_height(lib.qpos[[first]])]
    for alpha in (0.0, 0.5, 1.0):
        np.testing.assert_allclose(lowest_foot_height(got[alpha][4]), (1 - alpha) * ends[0].mean() + alpha * ends[1][0],
                                   atol=1e-3)
    assert abs(ends[0]).max() < 2e-3 and abs(ends[1]).max() < 2e-3
    with pytest.raises(ValueError, match="walk_end_blend"):
        CarryConfig(walk_end_blend=(0.6, 0.2))
