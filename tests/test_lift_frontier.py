"""benchmarks/lift_frontier.py: lift starts split by the box's starting height, grip starts by the reach-in share,
policy beside the hold-pose reference."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("torch")

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "lift_frontier.py"


def _load():
    spec = importlib.util.spec_from_file_location("lift_frontier", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_buckets_cover_every_world_and_holding_the_pose_lifts_nothing_from_the_floor(capsys):
    mod = _load()
    from coohoi_envs.config import PRESETS
    from coohoi_envs.scripted.episodes import hold_start_pose

    out = mod.play(dict(PRESETS["easy_aligned"]), hold_start_pose(), "lift", worlds=16, steps=40, seed=3)
    assert out["b0"].shape == (16,) and np.all(out["gain"] >= -1e-9)
    low, high = out["b0"] < 0.01, out["b0"] > 0.5
    assert low.any() and high.any()
    assert not out["lifted"][low].any()  # a box on the floor stays there under the start pose (40 steps > SPEC's 1 s)
    assert out["lifted"][high].all()  # a box handed high stays up for the first second (docs/env.md: lift starts)
    lines = mod.rows("hold", out)
    assert sum(int(line.split("|")[3]) for line in lines) == 16
    assert mod.main(["--policy", "carry_put", "--worlds", "8", "--seconds", "0.2"]) == 0
    said = capsys.readouterr().out
    assert "| hold the start pose |" in said and "| carry_put |" in said


def test_grip_buckets_start_along_the_reach_in_and_holding_the_pose_grips_only_from_the_grip_frame(capsys):
    """Grip starts per reach-in share: the pose held grips from the grip frame (hands already in the
    faces, SPEC §6 needs 0.5 s of it) and not from standing at the box; nothing is lifted."""
    mod = _load()
    from coohoi_envs.config import PRESETS
    from coohoi_envs.scripted.episodes import hold_start_pose

    lines = mod.grip_rows("hold", dict(PRESETS["easy_aligned"]), hold_start_pose, worlds=8, steps=30, seed=3)
    cells = [[c.strip() for c in line.split("|")[1:-1]] for line in lines]
    assert [c[1] for c in cells][0] == "reach-in 0.00-0.25" and cells[-1][1] == "grip frame"
    assert all(c[2] == "8" for c in cells)
    assert float(cells[0][3]) == 0.0 and float(cells[-1][3]) == 100.0  # gripped %
    assert all(float(c[4]) == 0.0 for c in cells)  # lifted %: the pose held does not lift
    assert mod.main(["--policy", "carry_put", "--start", "grip", "--worlds", "2", "--seconds", "0.1"]) == 0
    said = capsys.readouterr().out
    assert said.count("| carry_put |") == len(mod.GRIP_BUCKETS) and "reach-in 0.90-0.99" in said


@pytest.mark.parametrize("argv", [["--worlds", "0"], ["--start", "walk"], ["--policy", "no_such_policy"]])
def test_bad_arguments_exit_2(argv):
    with pytest.raises(SystemExit) as e:
        _load().main(argv)
    assert e.value.code == 2
