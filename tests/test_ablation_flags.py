"""The paper's ablations as env switches: whole-object observation, no stand point."""

import numpy as np
import pytest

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
    # the end's handle box: 0.5 m slab, the upper half of its 0.5 m height (objects/box.py BOX_GRIP_BAND)
    np.testing.assert_allclose(span(va), np.linalg.norm([0.5, 0.5, 0.25]), rtol=1e-5)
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


# ---------------------------------------------------------------- the MAPPO flags end to end
def test_method_names_carry_each_ablation():
    pytest.importorskip("torch")
    pytest.importorskip("torchrl")
    from coohoi_baselines.mappo.config import preset
    from coohoi_baselines.mappo.evaluate import method_name

    assert method_name(preset("tiny", init="none")) == "From Scratch"
    assert method_name(preset("tiny", init="some/run")) == "CooHOI (MAPPO, ours)"
    assert method_name(preset("tiny", init="some/run", no_stand_point=True)) == "CooHOI (MAPPO, ours) [no stand point]"
    assert method_name(preset("tiny", init="none", no_dynamics_obs=True, no_reverse_walk=True)) == (
        "From Scratch [no dynamics obs, no reverse walk]")


def test_no_reverse_walk_drops_every_backward_clip():
    from coohoi_baselines.mappo.ablations import is_backward, motion_library

    full, forward = motion_library(), motion_library(no_reverse_walk=True)
    assert any(is_backward(c) for c in full.clips)
    assert not any(is_backward(c) for c in forward.clips) and 0 < len(forward.clips) < len(full.clips)


def test_cli_ablation_flags_reach_the_env_the_motions_and_the_table(tmp_path, capsys):
    pytest.importorskip("torch")
    pytest.importorskip("torchrl")
    import torch

    from coohoi_baselines.mappo.config import MappoConfig
    from coohoi_baselines.mappo.trainer import make_coop_env
    from coohoi_envs.cli import main

    out = tmp_path / "abl"
    assert main(["train", "mappo", "--preset", "tiny", "--num-envs", "2", "--total-frames", "16", "--out", str(out),
                 "--seed", "1", "--no-progress", "--no-stand-point", "--no-dynamics-obs", "--no-reverse-walk",
                 "--env-set", "max_episode_steps=6", "agent_distance=2,3", "target_distance=2,3"]) == 0
    stored = torch.load(out / "checkpoint.pt", weights_only=True)["config"]
    assert stored["no_stand_point"] and stored["no_dynamics_obs"] and stored["no_reverse_walk"]
    env_cfg = make_coop_env(MappoConfig.from_dict(stored), 1).config
    assert (env_cfg.use_stand_point, env_cfg.whole_object_obs, env_cfg.face_backward) == (False, True, False)
    capsys.readouterr()
    assert main(["evaluate", str(out), "--episodes", "2", "--seeds", "1", "--device", "cpu"]) == 0
    assert "| Two Agent | From Scratch [no stand point, no dynamics obs, no reverse walk] | [15,40] | [2,3] |" in (
        capsys.readouterr().out)
