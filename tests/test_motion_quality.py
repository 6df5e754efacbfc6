"""SPEC §7 AMP-quality rules on the default motion set: no constant feature, no joint jump over
0.5 rad between frames, no single feature separating library from PD-tracked frames above 90 %."""

import numpy as np
import pytest

from coohoi_envs.motions import DEFAULT_MOTION_SET, MotionClip, MotionLibrary
from coohoi_envs.motions.quality import (JUMP_LIMIT, SEPARABILITY_LIMIT, amp_feature_names, constant_features,
                                         max_joint_jumps, pd_tracked_samples, single_feature_accuracy)
from coohoi_envs.terms.observations import amp_features


@pytest.fixture(scope="module")
def lib():
    return MotionLibrary.from_file(DEFAULT_MOTION_SET)


def structural_constants() -> set[str]:
    """Features constant for *any* state (random poses and velocities): no data can move them, and
    the simulator's are constant too (root_rot_tan_y: the heading is the x axis' own direction)."""
    rng = np.random.default_rng(0)
    n = 256
    q = rng.standard_normal((n, 4))
    f = amp_features(rng.standard_normal((n, 3)), q / np.linalg.norm(q, axis=1, keepdims=True),
                     rng.standard_normal((n, 3)), rng.standard_normal((n, 3)), rng.uniform(-1, 1, (n, 28)),
                     rng.standard_normal((n, 28)), rng.standard_normal((n, 4, 3)))
    names = amp_feature_names()
    return {names[i] for i in np.flatnonzero(np.ptp(f, axis=0) < 1e-9)}


def test_no_constant_feature(lib):
    assert structural_constants() == {"root_rot_tan_y"}
    assert set(constant_features(lib)) - structural_constants() == set()


def test_constant_feature_check_catches_a_constant(lib):
    """The check sees a feature the data holds still (the abdomen's roll zeroed in every clip)."""
    clips = []
    for c in lib.clips:
        c = MotionClip(**{k: getattr(c, k) for k in ("fps", "root_pos", "root_quat", "dof_pos", "name")})
        c.dof_pos[:, 0] = 0.0  # abdomen_x
        clips.append(c)
    assert "abdomen_x_vel" in constant_features(MotionLibrary(clips))


def test_no_joint_jump(lib):
    jumps = max_joint_jumps(lib)
    bad = {k: v for k, v in jumps.items() if v[0] > JUMP_LIMIT}
    assert not bad, bad


def test_single_feature_accuracy_is_a_best_threshold():
    rng = np.random.default_rng(0)
    a, b = rng.normal(0, 1, (4000, 3)), rng.normal(0, 1, (3000, 3))
    b[:, 1] += 10.0  # fully separable
    b[:, 2] += 1.0  # two unit Gaussians 1 apart: best threshold Φ(0.5) = 0.69
    acc = single_feature_accuracy(a, b)
    assert acc[0] < 0.55 and acc[1] == 1.0 and acc[2] == pytest.approx(0.69, abs=0.02)
    assert single_feature_accuracy(b, a)[2] == pytest.approx(acc[2])  # either side


def test_no_single_feature_separates_library_from_pd_tracking(lib):
    """Reference starts, PD targets = the clip's angles, 1 s or until the episode's fall (SPEC §6)."""
    s = pd_tracked_samples(lib, num_starts=48, horizon=1.0, seed=0)
    assert len(s.tracked) > 1000
    acc = single_feature_accuracy(s.library, s.tracked)
    names = amp_feature_names()
    worst = np.argsort(-acc)[:3]
    assert acc.max() <= SEPARABILITY_LIMIT, [(names[i], round(float(acc[i]), 3)) for i in worst]


def test_separability_check_catches_a_sagging_library(lib):
    """Clips floating 10 cm above the floor: their tracked copies drop, root height separates."""
    clips = [MotionClip(fps=c.fps, root_pos=c.root_pos + [0, 0, 0.1], root_quat=c.root_quat, dof_pos=c.dof_pos,
                        name=c.name) for c in lib.clips]
    s = pd_tracked_samples(MotionLibrary(clips, lib.weights), num_starts=16, horizon=1.0, seed=0)
    acc = single_feature_accuracy(s.library, s.tracked)
    assert acc[amp_feature_names().index("root_height")] > SEPARABILITY_LIMIT
