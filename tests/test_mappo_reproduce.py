"""``coohoi reproduce --preset tiny``: both stages, the from-scratch baseline, evaluation, table and curves."""

import csv

import pytest

pytest.importorskip("torch")
pytest.importorskip("torchrl")

from coohoi_envs.cli import main  # noqa: E402


def test_reproduce_tiny_end_to_end(tmp_path, capsys):
    out = tmp_path / "repro"
    assert main(["reproduce", "--preset", "tiny", "--out", str(out), "--no-progress"]) == 0
    for stage in ("stage1_amp", "stage2_mappo", "scratch_mappo"):
        assert (out / stage / "checkpoint.pt").exists(), stage
    rows = list(csv.DictReader(open(out / "table.csv")))
    assert [(r["Agent Number"], r["Method"]) for r in rows] == [
        ("Single Agent", "CooHOI (AMP, ours)"), ("Two Agent", "From Scratch"), ("Two Agent", "CooHOI (MAPPO, ours)")]
    assert "| Two Agent | From Scratch |" in (out / "table.md").read_text()
    assert (out / "curves_stage1.png").stat().st_size > 0 and (out / "curves_stage2.png").stat().st_size > 0
    # stage 2 started from stage 1
    import json
    assert json.loads((out / "stage2_mappo" / "config.json").read_text())["init"] == str(out / "stage1_amp")
    # a second call skips the trained stages and rewrites the table
    capsys.readouterr()
    assert main(["reproduce", "--preset", "tiny", "--out", str(out), "--no-progress"]) == 0
    assert capsys.readouterr().out.count("already trained, skipping") == 3
