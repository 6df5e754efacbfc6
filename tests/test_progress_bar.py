"""The training progress bar: torchrl's INFO lines quiet while it is open, no ``sr=nan`` (issue 16 part 4);
``coohoi train`` writes its curves PNG (issue 16 part 6); ``coohoi evaluate`` prints the seeds
the docs name (issue 16 part 7)."""

import logging
import math

import pytest

pytest.importorskip("torchrl")

from coohoi_baselines.common.logger import ProgressBar  # noqa: E402
from coohoi_envs.cli import main  # noqa: E402


def test_nan_metric_keeps_the_last_value():
    bar = ProgressBar(100, enabled=True)
    bar.update(10, {"episodes/success_rate": 0.25, "time/fps": 100.0})
    bar.update(10, {"episodes/success_rate": math.nan, "time/fps": 120.0})
    shown = bar.bar.postfix
    bar.close()
    assert "sr=0.25" in shown and "nan" not in shown and "fps=120" in shown


def test_torchrl_info_is_quiet_while_the_bar_is_open_and_restored_after():
    log = logging.getLogger("torchrl")
    before = log.level
    with ProgressBar(10, enabled=False):
        assert not log.isEnabledFor(logging.INFO) and log.isEnabledFor(logging.WARNING)
    assert log.level == before


def test_train_writes_curves_png_and_evaluate_prints_the_seeds_it_uses(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["train", "amp", "--preset", "tiny", "--out", str(out), "--env-set", "max_episode_steps=6"]) == 0
    png = out / "curves.png"
    assert png.stat().st_size > 1000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # `coohoi plot RUN` draws the same curves from metrics.csv alone (a run stopped before its end)
    png.unlink()
    assert main(["plot", str(out)]) == 0
    assert png.stat().st_size > 1000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    capsys.readouterr()
    assert main(["evaluate", str(out), "--episodes", "2", "--seeds", "2", "--env-set", "max_episode_steps=6"]) == 0
    printed = capsys.readouterr().out
    # docs/baselines.md and docs/reference.md: evaluation seeds are 1000, 1001, ...
    assert "seed 1000:" in printed and "seed 1001:" in printed and "seed 0:" not in printed
