"""RunLogger: metrics.csv keeps every metric, including those that start after the first row."""

import math

import pytest

pytest.importorskip("torch")

from coohoi_baselines.common.logger import RunLogger, read_metrics  # noqa: E402


def test_a_metric_that_starts_later_gets_a_column_blank_before(tmp_path):
    log = RunLogger(tmp_path, tensorboard=False)
    log.log(1, 10, {"loss_critic": 1.0})  # a critic warm-up iteration: no actor losses yet
    log.log(2, 20, {"loss_critic": 0.5, "loss_put_prior": 0.25})
    log.log(3, 30, {"loss_critic": 0.4, "loss_put_prior": 0.2})
    log.close()
    m = read_metrics(tmp_path / "metrics.csv")
    assert m["iteration"] == [1.0, 2.0, 3.0]
    assert m["loss_critic"] == [1.0, 0.5, 0.4]
    assert math.isnan(m["loss_put_prior"][0]) and m["loss_put_prior"][1:] == [0.25, 0.2]


def test_resume_keeps_the_widened_columns(tmp_path):
    log = RunLogger(tmp_path, tensorboard=False)
    log.log(1, 10, {"a": 1.0})
    log.log(2, 20, {"a": 2.0, "b": 3.0})
    log.close()
    log = RunLogger(tmp_path, resume_iteration=1, tensorboard=False)  # rows after 1 are dropped
    log.log(2, 20, {"a": 5.0, "b": 6.0})
    log.close()
    m = read_metrics(tmp_path / "metrics.csv")
    assert m["a"] == [1.0, 5.0] and math.isnan(m["b"][0]) and m["b"][1] == 6.0
