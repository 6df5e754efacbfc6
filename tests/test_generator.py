"""Procedural clip generator: the gait-initiation speed ramp."""

from dataclasses import replace

import numpy as np
import pytest

from coohoi_envs.motions.generator import FPS, Gait, walk_clip


def _root_speed(clip):
    return np.linalg.norm(np.gradient(clip.root_pos[:, :2], 1 / FPS, axis=0), axis=1)


def test_no_ramp_is_the_steady_gait():
    g = Gait(forward=0.8)
    a, b = walk_clip("a", g), walk_clip("b", replace(g, ramp_time=0.0, ramp_from=0.3))
    np.testing.assert_array_equal(a.root_pos, b.root_pos)
    np.testing.assert_array_equal(a.dof_pos, b.dof_pos)


@pytest.mark.parametrize("ramp_from", [0.0, 0.5])
def test_ramp_starts_at_its_fraction_and_reaches_full_speed(ramp_from):
    steady = Gait(forward=1.0, sway=0.0)  # no sway: the root speed is the path speed
    ramped = replace(steady, ramp_time=1.5, ramp_from=ramp_from)
    clip, clip_steady = walk_clip("r", ramped, duration=3.0), walk_clip("s", steady, duration=3.0)
    v, v_steady = _root_speed(clip), _root_speed(clip_steady)
    assert v[1:4].mean() == pytest.approx(ramp_from * v_steady[1:4].mean(), abs=0.02)
    after = int(1.6 * FPS)
    np.testing.assert_allclose(v[after:-1], v_steady[after:-1], atol=1e-6)
    assert np.all(np.diff(v[1:after]) > -1e-9)  # speeds up monotonically, never overshoots
    assert v[: after].max() <= 1.0 + 1e-6
    # Progress lost to the ramp: (1 - ramp_from) × the smoothstep's mean deficit (T/2) × speed.
    lag = clip_steady.root_pos[-1, 0] - clip.root_pos[-1, 0]
    assert lag == pytest.approx((1 - ramp_from) * 0.75, abs=1e-6)
