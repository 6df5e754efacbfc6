"""`coohoi demo` and the CLI registry."""

import imageio
import numpy as np

from coohoi_envs import cli
from coohoi_envs.demo import run_demo


def test_demo_writes_video_and_holds_the_box(tmp_path):
    out = tmp_path / "demo.gif"
    r = run_demo(str(out), seconds=2.0, width=64, height=48)
    frames = imageio.mimread(out)
    assert len(frames) == r["frames"] == 61 and frames[0].shape[:2] == (48, 64)
    assert np.std(frames[-1]) > 5
    # the script keeps the 5 kg box well off the floor and between the hands
    assert r["box_height_min"] > 0.4 and r["reward_held_mean"] > 0.7


def test_cli_lists_commands_and_runs_demo(tmp_path, capsys):
    parser = cli.build_parser()
    names = set(parser._subparsers._group_actions[0].choices)
    assert {"demo", "render", "motions"} <= names
    assert cli.main(["demo", "--policy", "none", "--out", str(tmp_path / "d.gif"), "--seconds", "0.5", "--width", "32",
                     "--height", "24", "--strip", str(tmp_path / "s.png"), "--strip-frames", "4"]) == 0
    assert "box above its resting height" in capsys.readouterr().out
    strip, video = imageio.v2.imread(tmp_path / "s.png"), imageio.mimread(tmp_path / "d.gif")
    assert strip.shape[:2] == (24, 4 * 32)  # four frames side by side: the first, ..., the last
    def close(a, b):  # the GIF's palette moves colours a little
        return np.abs(a.astype(float) - b[..., :3].astype(float)).mean() < 8

    assert close(strip[:, :32], video[0]) and close(strip[:, -32:], video[-1])
    assert not close(strip[:, :32], np.zeros_like(video[0]))


def test_cli_registry_raises_for_a_missing_module_of_ours():
    """Only a missing optional extra becomes an 'unavailable' command (tests/test_cli_errors.py)."""
    import pytest

    with pytest.raises(ModuleNotFoundError, match="no_such_module"):
        cli.build_parser({"ghost": "coohoi_envs.no_such_module:add_parser"})


def test_default_demo_is_the_shipped_carry_policy(tmp_path, capsys):
    """The README's first command shows the learnt carry (issue 14: the default demo once it carries)."""
    import pytest

    pytest.importorskip("torch")
    assert cli.main(["demo", "--out", str(tmp_path / "d.gif"), "--seconds", "0.3", "--width", "32",
                     "--height", "24"]) == 0
    said = capsys.readouterr().out
    assert "frames from a holding start" in said and "box" in said
    assert len(imageio.mimread(tmp_path / "d.gif")) == 10  # 0.3 s at 30 Hz, plus the first frame


def test_default_demo_without_the_baselines_extra_falls_back_to_the_script(tmp_path, capsys, monkeypatch):
    import sys

    from coohoi_envs import demo

    # the policy demo cannot be imported (as without torch): None in sys.modules halts its import
    monkeypatch.setitem(sys.modules, demo.POLICY_DEMO, None)
    assert cli.main(["demo", "--out", str(tmp_path / "d.gif"), "--seconds", "0.2", "--width", "32",
                     "--height", "24"]) == 0
    said = capsys.readouterr().out
    assert "showing the scripted demo" in said and "box above its resting height" in said
    # another policy than the default one needs the extra: one line, exit 2
    assert cli.main(["demo", "--policy", "carry_hold", "--out", str(tmp_path / "e.gif")]) == 2
    assert "baselines extra" in capsys.readouterr().err


def test_the_env_package_names_the_policy_demo_without_importing_the_baselines():
    """coohoi_envs.demo finds the policy demo by name (as the CLI its commands): no import of the
    trainers' package in the env package's demo module."""
    import ast
    import importlib
    import inspect

    from coohoi_envs import demo

    tree = ast.parse(inspect.getsource(demo))
    named = [n.module if isinstance(n, ast.ImportFrom) else a.name for n in ast.walk(tree)
             if isinstance(n, (ast.Import, ast.ImportFrom)) for a in getattr(n, "names", [])]
    assert not [m for m in named if m and m.startswith("coohoi_baselines")]
    policy_demo = importlib.import_module(demo.POLICY_DEMO)
    assert callable(policy_demo.run_policy_demo) and callable(policy_demo.load)
