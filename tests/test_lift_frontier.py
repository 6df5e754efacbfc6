"""benchmarks/lift_frontier.py: lift starts split by the box's starting height, policy beside the hold-pose reference."""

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

    out = mod.play(dict(PRESETS["easy_aligned"]), mod.hold_pose(), "lift", worlds=16, steps=40, seed=3)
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


def test_bad_arguments_exit_2():
    with pytest.raises(SystemExit) as e:
        _load().main(["--worlds", "0"])
    assert e.value.code == 2
