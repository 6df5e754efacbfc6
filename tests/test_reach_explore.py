"""The reach's exploration (amp/reach_explore.py): the arms' σ raised only where a walk ends at the
box, read from the observation, so the rollout's log-probs are the ones the PPO loss recomputes."""

import math

import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")

from coohoi_baselines.amp.config import preset  # noqa: E402
from coohoi_baselines.amp.reach_explore import ReachExploration  # noqa: E402
from coohoi_baselines.amp.trainer import AmpTrainer  # noqa: E402
from coohoi_envs.config import PRESETS, START_TYPES  # noqa: E402
from coohoi_envs.humanoid import DOF_NAMES  # noqa: E402

ARMS = torch.tensor([("shoulder" in n or "elbow" in n) for n in DOF_NAMES])
# default starts a step from the stand point (approach_scale), walking starts 1-3 m out, grip starts
# with the hands in the grip faces, holding starts with the box up
ENV = dict(PRESETS["easy_aligned"], start_mix={"default": 0.25, "walking": 0.25, "grip": 0.25, "holding": 0.25},
           approach_scale=0.05, max_episode_steps=6)


def test_only_rows_at_the_box_with_the_hands_off_the_grips_explore_the_reach():
    tr = AmpTrainer(preset("tiny", env_kwargs=ENV, seed=5, num_envs=32, reach_explore_log_std=-1.5,
                           exploration_log_std=-3.7), None)
    try:
        td = tr._rollout()[0][:, 0]  # the episodes' first steps: the start states themselves
        obs = td.get(("humanoid", "observation"))[:, 0]
        start = [START_TYPES[int(c)] for c in td.get(("humanoid", "info", "start_type"))[:, 0].round()]
        rows = tr.policy.scale_rule.rows(obs)
        # the observation's reading of the hands and grip points is the env's own
        grip = td.get(("humanoid", "info", "grip_distance"))[:, 0].reshape(-1)
        assert torch.allclose(tr.policy.scale_rule.grip_distance(obs), grip, atol=2e-3)
        for kind, want in (("default", True), ("walking", False), ("grip", False), ("holding", False)):
            got = [bool(r) for r, s in zip(rows, start) if s == kind]
            assert got and all(g == want for g in got), (kind, got)
        scale = td.get(("humanoid", "scale"))[:, 0]
        explore, base = math.exp(-1.5), math.exp(-3.7)
        assert torch.allclose(scale[rows][:, ARMS], torch.full_like(scale[rows][:, ARMS], explore))
        assert torch.allclose(scale[rows][:, ~ARMS], torch.full_like(scale[rows][:, ~ARMS], base))
        assert torch.allclose(scale[~rows], torch.full_like(scale[~rows], base))
        # the loss's recomputation from the stored observation gives the rollout's log-probs
        again = tr.actor.get_dist(td.select(("humanoid", "observation"))).log_prob(td.get(("humanoid", "action")))
        assert torch.allclose(again, td.get(("humanoid", "action_log_prob")), atol=1e-5)
    finally:
        tr.close()


def test_the_rule_reads_the_observation_and_is_off_by_default():
    rule = ReachExploration(-1.0, 0.6, 28)
    obs = torch.zeros(2, 298)
    obs[:, 295:297] = torch.tensor([[0.3, 0.0], [0.7, 0.0]])  # stand point 0.3 m / 0.7 m ahead
    # a handle box on the floor 0.2-0.4 m ahead, its side faces at y = -0.25 and +0.25
    import numpy as np
    from coohoi_envs.terms.observations import BOX_VERTEX_SIGNS

    verts = torch.as_tensor(BOX_VERTEX_SIGNS * np.array([0.1, 0.25, 0.25]) + np.array([0.5, 0.0, 0.25]), dtype=torch.float32)
    obs[:, 223:247] = obs[:, 262:286] = verts.flatten()  # at rest: as at the (resting) target pose
    assert rule.rows(obs).tolist() == [True, False]  # hands at the origin: far from the grips
    hands = obs[:, 1:43].view(2, 14, 3)
    from coohoi_envs.humanoid import HAND_INDEX

    hands[:, HAND_INDEX[0] - 1] = torch.tensor([0.5, -0.25, 0.25])
    hands[:, HAND_INDEX[1] - 1] = torch.tensor([0.5, 0.3, 0.25])  # 5 cm off its face: at the grips
    assert rule.rows(obs).tolist() == [False, False]
    obs[:, 223:247] = (verts + torch.tensor([0.0, 0.0, 0.06])).flatten()  # hands off the grips, box 6 cm up
    hands[:, HAND_INDEX[1] - 1] = torch.tensor([0.5, 0.6, 0.25])
    assert rule.rows(obs).tolist() == [False, False]
    out = rule(obs, torch.full((2, 28), 0.01))
    assert torch.equal(out, torch.full((2, 28), 0.01))
    assert preset("tiny").reach_explore_log_std is None
    tr_rule = AmpTrainer(preset("tiny", seed=1), None)
    try:
        assert tr_rule.policy.scale_rule is None
    finally:
        tr_rule.close()
    for bad, said in ((dict(reach_explore_log_std=3.0), "reach_explore_log_std must be None or a number in [-10, 1]"),
                      (dict(reach_explore_radius=0.0), "reach_explore_radius must be in (0, 5]")):
        with pytest.raises(ValueError, match=said.replace("(", r"\(").replace("[", r"\[").replace("]", r"\]")):
            preset("tiny", **bad)


def test_mappo_refuses_the_reach_exploration():
    from coohoi_baselines.mappo.config import preset as mappo_preset

    with pytest.raises(ValueError, match="reach_explore_log_std=-2.0 is AMP-only"):
        mappo_preset("tiny", reach_explore_log_std=-2.0)
