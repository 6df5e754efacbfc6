"""Run logging: one CSV row and one TensorBoard scalar set per iteration.

``metrics.csv`` columns are fixed by the first row. On resume, rows past the checkpoint's
iteration (written by a run killed between checkpoints) are dropped, so the log matches the
state the run continues from; TensorBoard gets the re-run steps again under the same tags.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Mapping, Optional

STEP_COLUMNS = ("iteration", "frames")


class RunLogger:
    """CSV (``metrics.csv``) and TensorBoard (``tb/``) scalars for a run directory."""

    def __init__(self, out_dir: Path, resume_iteration: Optional[int] = None, tensorboard: bool = True) -> None:
        self.dir = Path(out_dir)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.csv_path = self.dir / "metrics.csv"
        self.columns: Optional[list[str]] = None
        if resume_iteration is not None and self.csv_path.exists():
            self._truncate(resume_iteration)
        elif self.csv_path.exists():
            self.csv_path.unlink()
        self.tb = None
        if tensorboard:
            try:
                from torch.utils.tensorboard import SummaryWriter

                self.tb = SummaryWriter(str(self.dir / "tb"))
            except ImportError:  # tensorboard is optional at run time
                self.tb = None

    def _truncate(self, iteration: int) -> None:
        with open(self.csv_path, newline="") as f:
            rows = list(csv.DictReader(f))
        if not rows:
            return
        self.columns = list(rows[0].keys())
        keep = [r for r in rows if int(r["iteration"]) <= iteration]
        with open(self.csv_path, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=self.columns)
            w.writeheader()
            w.writerows(keep)

    def log(self, iteration: int, frames: int, metrics: Mapping[str, float]) -> None:
        row = {"iteration": iteration, "frames": frames, **{k: float(v) for k, v in metrics.items()}}
        new = self.columns is None
        if new:
            self.columns = list(STEP_COLUMNS) + sorted(k for k in row if k not in STEP_COLUMNS)
        with open(self.csv_path, "a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=self.columns, extrasaction="ignore")
            if new:
                w.writeheader()
            w.writerow(row)
        if self.tb is not None:
            for k, v in metrics.items():
                if math.isfinite(float(v)):
                    self.tb.add_scalar(k, float(v), frames)

    def flush(self) -> None:
        if self.tb is not None:
            self.tb.flush()

    def close(self) -> None:
        if self.tb is not None:
            self.tb.close()
            self.tb = None


def read_metrics(path: Path) -> dict[str, list[float]]:
    """``metrics.csv`` as column → list of floats (blank cells become NaN)."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    cols = rows[0].keys() if rows else []
    return {c: [float(r[c]) if r[c] != "" else math.nan for r in rows] for c in cols}
