"""Evaluation's stage columns (SPEC §6) and its two reference controllers."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")

from coohoi_baselines.common.collect import GROUP  # noqa: E402
from coohoi_baselines.common.envs import make_env  # noqa: E402
from coohoi_baselines.common.evaluation import (  # noqa: E402
    COLUMNS, EpisodeStats, HoldStartPose, RandomActions, markdown_table, run_episodes, split_rows,
)
from coohoi_envs.humanoid import action_map  # noqa: E402
from coohoi_envs.terms.stage_metrics import STAGES  # noqa: E402

ENV = dict(agent_distance=(1.0, 2.0), target_distance=(1.0, 2.0), max_episode_steps=40)


def test_hold_start_pose_holds_each_episodes_initial_joint_angles():
    env = make_env("CooHOI-Carry-v0", 3, **ENV)
    ctrl = HoldStartPose(env)
    env.set_seed(0)
    td = env.reset()
    first = env.core.dof_pos()
    td = ctrl(td)
    a0 = td.get((GROUP, "action")).numpy()
    np.testing.assert_allclose(a0, action_map().actions(first), atol=1e-6)
    for _ in range(5):
        td, nxt = env.step_and_maybe_reset(td)
        td = ctrl(nxt)
    assert not np.allclose(env.core.dof_pos(), first)  # the joints moved, the targets did not
    np.testing.assert_allclose(td.get((GROUP, "action")).numpy(), a0, atol=1e-6)
    # a world that starts a new episode takes its new initial angles
    env.core.reset(np.array([1]))
    td = ctrl(td)
    np.testing.assert_allclose(td.get((GROUP, "action")).numpy()[1], action_map().actions(env.core.dof_pos()[1]),
                               atol=1e-6)


def test_run_episodes_records_stages_and_start_types_per_episode():
    env = make_env("CooHOI-Carry-v0", 4, **ENV)
    stats = run_episodes(env, RandomActions(env, seed=0), episodes=8, seed=3)
    assert stats.stages.shape == (8, len(STAGES)) and stats.stages.dtype == bool
    assert np.all(stats.start_type == 0)  # default starts
    fell = STAGES.index("fell")
    np.testing.assert_array_equal(stats.stages[:, fell], stats.reason == 1)  # a fall ends the episode
    # random actions: the humanoid collapses; nothing is lifted or reached in 40 steps from 1-2 m
    assert stats.stages[:, fell].mean() > 0.5 and not stats.stages[:, STAGES.index("lifted")].any()
    # same seed, same controller seed: the same episodes
    again = run_episodes(env, RandomActions(env, seed=0), episodes=8, seed=3)
    np.testing.assert_array_equal(stats.stages, again.stages)
    np.testing.assert_allclose(stats.distance, again.distance)


def test_rows_split_by_start_type_with_stage_columns():
    stages = np.zeros((4, len(STAGES)), bool)
    stages[:2, STAGES.index("reached")] = True  # the two reference starts reached, the defaults did not
    stages[1, STAGES.index("fell")] = True
    st = EpisodeStats(success=np.array([False, True, False, False]), distance=np.array([1.0, 0.1, 2.0, 2.0]),
                      reason=np.array([0, 1, 0, 0]), stages=stages, start_type=np.array([1, 1, 0, 0]))
    rows = split_rows(1, "m", (2, 5), (1, 3), 0.0, [st])
    assert [r["Start"] for r in rows] == ["all", "default", "reference"]
    assert [r["Reached (%)"] for r in rows] == ["50.0", "0.0", "100.0"]
    assert [r["Fell (%)"] for r in rows] == ["25.0", "0.0", "50.0"]
    assert [r["Success Rate (%)"] for r in rows] == ["25.00", "0.00", "50.00"]
    md = markdown_table(rows)
    assert md.splitlines()[0] == "| " + " | ".join(COLUMNS) + " |"
    assert len(split_rows(1, "m", (2, 5), (1, 3), 0.0, [st.subset(st.start_type == 0)])) == 1  # one type: one row


def test_write_tables_keeps_a_dot_in_the_stem(tmp_path):
    """``--out eval/near_0.2`` names its tables near_0.2.csv / .md (session 22 got near_0.md and
    overwrote one setting's table with another's); a .md / .csv ending is not doubled."""
    from coohoi_baselines.common.evaluation import write_tables

    rows = [{"Method": "x"}]
    csv_a, md_a = write_tables(rows, tmp_path / "near_0.2")
    csv_b, md_b = write_tables(rows, tmp_path / "near_0.5")
    assert (csv_a.name, md_a.name, csv_b.name, md_b.name) == ("near_0.2.csv", "near_0.2.md", "near_0.5.csv", "near_0.5.md")
    assert md_a.exists() and md_b.exists() and md_a != md_b
    assert [p.name for p in write_tables(rows, tmp_path / "table.md")] == ["table.csv", "table.md"]
    from coohoi_baselines.common.evaluation import reference_stem

    # the reference controllers' tables sit beside, never on, the policy's (old: table.md_reference → table.csv)
    assert reference_stem(tmp_path / "table.md") == tmp_path / "table_reference"
    assert reference_stem(tmp_path / "near_0.2") == tmp_path / "near_0.2_reference"
