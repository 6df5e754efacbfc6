"""SPEC §5's ranking of canonical synthetic episodes, scored with the env's own reward terms.

Easy config (0.5 m box × 0.9–1.1, agent and target 1–3 m, the facing handle), 500 draws, mean
per-step r_G: stand still < walk to the stand point < hands on the box < lift in place (at least
20 % above hands on the box) < carry to near the target < placed.
"""

import dataclasses

import numpy as np
import pytest

from coohoi_envs.config import CarryConfig
from coohoi_envs.scripted.reward_episodes import EPISODE_TYPES, easy_draws, episode_terms, ranking_table


@pytest.fixture(scope="module")
def table():
    return {row["episode"]: row for row in ranking_table(num_draws=500, seed=0)}


def test_each_stage_pays_more_than_the_one_before(table):
    means = [table[k]["mean_r_G"] for k in EPISODE_TYPES]
    assert all(a < b for a, b in zip(means, means[1:])), dict(zip(EPISODE_TYPES, means))
    returns = [table[k]["return"] for k in EPISODE_TYPES]
    assert all(a < b for a, b in zip(returns, returns[1:])), dict(zip(EPISODE_TYPES, returns))


def test_lift_in_place_pays_20_percent_over_hands_on_the_box(table):
    assert table["lift in place"]["mean_r_G"] >= 1.2 * table["hands on the box"]["mean_r_G"]


def test_object_terms_pay_nothing_for_a_resting_box(table):
    # the first version paid r_carry ≈ 0.21 a step for a box lying on the floor
    for kind in ("stand still", "walk to the stand point", "hands on the box"):
        assert table[kind]["reward_carry"] == 0.0 and table[kind]["reward_lift"] == 0.0


def test_without_the_lift_term_the_ranking_check_fails():
    """The check can fail: with r_lift weighted 0, lifting in place earns almost nothing more."""
    cfg = dataclasses.replace(CarryConfig(), task_weights=(0.3, 0.4, 0.0, 0.5))
    draws = easy_draws(500, seed=0)
    hands = episode_terms("hands on the box", draws, cfg)["reward"].mean()
    lift = episode_terms("lift in place", draws, cfg)["reward"].mean()
    assert lift < 1.2 * hands


def test_synthetic_episodes_reach_their_stages():
    draws = easy_draws(50, seed=1)
    walk = episode_terms("walk to the stand point", draws)
    assert np.all(walk["reward_walk"][:, -1] == 1.0)  # at the stand point
    hands = episode_terms("hands on the box", draws)
    assert np.allclose(hands["reward_held"][:, -1], 1.0)  # each hand on its grip point
    lift = episode_terms("lift in place", draws)
    assert np.allclose(lift["reward_lift"][:, -1], 1.0)
    placed = episode_terms("placed", draws)
    assert np.allclose(placed["reward"][:, -1], 1.0)  # the whole task done: r_G = 1


def test_the_cpu_curriculum_presets_weights_keep_the_ranking():
    """The preset's r_face 0.3 and r_carry_speed 0.4 (SPEC §5: 0.2 and none) still pay each stage
    more than the one before (coohoi_baselines is optional: skipped without it)."""
    amp_config = pytest.importorskip("coohoi_baselines.amp.config")
    env = amp_config.preset("cpu-curriculum").env_kwargs
    cfg = dataclasses.replace(CarryConfig(), face_weight=env["face_weight"], carry_speed_weight=env["carry_speed_weight"])
    assert cfg.carry_speed_weight > 0
    rows = {row["episode"]: row for row in ranking_table(num_draws=200, seed=0, cfg=cfg)}
    means = [rows[k]["mean_r_G"] for k in EPISODE_TYPES]
    assert all(a < b for a, b in zip(means, means[1:])), dict(zip(EPISODE_TYPES, means))


def test_the_put_weight_keeps_the_ranking_and_pays_placing_over_holding_near():
    """r_put (config put_weight; not in SPEC §5) keeps each stage paying more than the one before,
    and widens placed's lead over carrying to near the target and holding the box up there."""
    base = dataclasses.replace(CarryConfig(), face_weight=0.3, carry_speed_weight=0.4, face_done_near=True)
    gaps = []
    for cfg in (base, dataclasses.replace(base, put_weight=1.0)):
        rows = {row["episode"]: row for row in ranking_table(num_draws=200, seed=0, cfg=cfg)}
        means = [rows[k]["mean_r_G"] for k in EPISODE_TYPES]
        assert all(a < b for a, b in zip(means, means[1:])), dict(zip(EPISODE_TYPES, means))
        assert rows["lift in place"]["mean_r_G"] >= 1.2 * rows["hands on the box"]["mean_r_G"]
        gaps.append(rows["placed"]["mean_r_G"] - rows["carry to near the target"]["mean_r_G"])
    assert gaps[1] > 2 * gaps[0], gaps


@pytest.mark.parametrize("height", [(0.0, 0.0), (0.45, 0.84)])
def test_the_stance_weight_keeps_the_ranking(height):
    """r_stance (config stance_weight; not in SPEC §5) at the weight session 34's run trains with,
    with and without its height term (session 35), on top of the preset's r_face, r_carry_speed
    and r_put, keeps each stage paying more than the one before and the lift 20 % over the hands
    on the box."""
    cfg = dataclasses.replace(CarryConfig(), face_weight=0.3, carry_speed_weight=0.4, face_done_near=True,
                              put_weight=1.0, stance_weight=0.3, stance_height=height)
    rows = {row["episode"]: row for row in ranking_table(num_draws=200, seed=0, cfg=cfg)}
    means = [rows[k]["mean_r_G"] for k in EPISODE_TYPES]
    assert all(a < b for a, b in zip(means, means[1:])), dict(zip(EPISODE_TYPES, means))
    assert rows["lift in place"]["mean_r_G"] >= 1.2 * rows["hands on the box"]["mean_r_G"]
    assert rows["walk to the stand point"]["reward_stance"] > rows["stand still"]["reward_stance"]
