"""The paper's ablations as env switches: whole-object observation, no stand point."""

import numpy as np

from coohoi_envs.config import COOP_DEFAULTS, CarryConfig
from coohoi_envs.core import CarryCore


def _pair(**flags):
    base = dict(COOP_DEFAULTS, size_scale=(1.0, 1.0))
    a, b = CarryCore(CarryConfig(**base), num_worlds=3, seed=5), CarryCore(CarryConfig(**base, **flags), num_worlds=3, seed=5)
    a.reset()
    b.reset()
    return a, b, a.compute(), b.compute()


def test_whole_object_observation_sees_the_long_box_not_its_end():
    a, b, ra, rb = _pair(whole_object_obs=True)
    lay = a.obs_layout
    va = ra.obs[..., lay["handle_bbox"]].reshape(3, 2, 8, 3)
    vb = rb.obs[..., lay["handle_bbox"]].reshape(3, 2, 8, 3)
    span = lambda v: np.linalg.norm(v[..., 7, :] - v[..., 0, :], axis=-1)  # noqa: E731  (box diagonal)
    np.testing.assert_allclose(span(va), np.linalg.norm([0.5, 0.5, 0.5]), rtol=1e-5)  # the 0.5 m end box
    np.testing.assert_allclose(span(vb), np.linalg.norm([2.0, 0.5, 0.5]), rtol=1e-5)  # the whole 2 m box
    # both agents now see the same held point (the object's centre) ...
    hp = rb.obs[..., lay["handle_pos"]]
    obj = b._xpos[:, b.idx.object_body]
    assert np.abs(hp[:, 0, 2] - hp[:, 1, 2]).max() < 1e-5 and np.allclose(hp[:, 0, 2], obj[:, 2] - 0.0, atol=1e-5)
    # ... while the stand point, the rewards and the humanoid state are unchanged
    for f in ("stand_point", "root_height", "body_pos", "body_vel"):
        np.testing.assert_allclose(ra.obs[..., lay[f]], rb.obs[..., lay[f]], atol=1e-6)
    for k in ra.terms:
        np.testing.assert_array_equal(ra.terms[k], rb.terms[k])


def test_no_stand_point_zeroes_it_and_walks_to_the_nearest_face():
    a, b, ra, rb = _pair(use_stand_point=False)
    lay = a.obs_layout
    assert np.all(rb.obs[..., lay["stand_point"]] == 0.0)
    assert np.any(ra.obs[..., lay["stand_point"]] != 0.0)
    np.testing.assert_array_equal(ra.terms["reward_held"], rb.terms["reward_held"])
    # put agent 0 of world 0 right at the middle of a long side: 1 with no stand point, < 1 with one
    for core in (a, b):
        o = core._xpos[0, core.idx.object_body]
        side = core._xmat[0, core.idx.object_body].reshape(3, 3)[:, 1]
        r = core.idx.root_qpos[0]
        core._qpos[0, r:r + 2] = (o + side * (0.25 + 0.1))[:2]
        core.batch.forward(np.array([0]))
    wa, wb = a.compute().terms["reward_walk"][0, 0], b.compute().terms["reward_walk"][0, 0]
    assert wb == 1.0 and wa < 1.0
