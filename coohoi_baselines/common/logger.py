"""Run logging: one CSV row and one TensorBoard scalar set per iteration.

``metrics.csv`` columns are fixed by the first row. On resume, rows past the checkpoint's
iteration (written by a run killed between checkpoints) are dropped, so the log matches the
state the run continues from; TensorBoard gets the re-run steps again under the same tags.
"""

from __future__ import annotations

import csv
import logging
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
        elif extra := sorted(set(row).difference(self.columns)):
            # a metric that starts later (the actor's losses after a critic warm-up): widen the
            # header and rewrite the rows so far with blank cells, rather than drop it for the run
            self._widen(extra)
        with open(self.csv_path, "a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=self.columns)
            if new:
                w.writeheader()
            w.writerow(row)
        if self.tb is not None:
            for k, v in metrics.items():
                if math.isfinite(float(v)):
                    self.tb.add_scalar(k, float(v), frames)

    def _widen(self, extra: list[str]) -> None:
        with open(self.csv_path, newline="") as f:
            rows = list(csv.DictReader(f))
        self.columns = self.columns + extra
        with open(self.csv_path, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=self.columns, restval="")
            w.writeheader()
            w.writerows(rows)

    def flush(self) -> None:
        if self.tb is not None:
            self.tb.flush()

    def close(self) -> None:
        if self.tb is not None:
            self.tb.close()
            self.tb = None


# progress-bar field → (metric, format); a field whose metric is NaN this iteration (no episode
# ended, so no success rate) shows its last finite value
# the headline is what episodes reached (SPEC §6 stage metrics), not per-step reward means
PROGRESS_FIELDS = {"fps": ("time/fps", "{:.0f}"), "reached": ("stages/all/reached", "{:.2f}"),
                   "gripped": ("stages/all/gripped", "{:.2f}"), "lifted": ("stages/all/lifted", "{:.2f}"),
                   "sr": ("episodes/success_rate", "{:.2f}"), "acc": ("disc/acc_policy", "{:.2f}")}
QUIET_LOGGERS = ("torchrl",)  # INFO lines (e.g. "Initialized LazyTensorStorage") would break the bar


class ProgressBar:
    """The training progress bar (tqdm over frames), as a context manager.

    While open, the loggers of ``QUIET_LOGGERS`` print warnings and errors only, so their INFO
    lines do not land inside the bar; NaN metrics keep the last value shown.
    """

    def __init__(self, total: int, initial: int = 0, enabled: bool = True) -> None:
        from tqdm import tqdm

        self.bar = tqdm(total=total, initial=min(initial, total), unit="frame", disable=not enabled,
                        dynamic_ncols=True)
        self._shown: dict[str, str] = {}
        self._levels = {name: logging.getLogger(name).level for name in QUIET_LOGGERS}
        for name in QUIET_LOGGERS:
            logging.getLogger(name).setLevel(max(logging.WARNING, self._levels[name]))

    @property
    def n(self) -> int:
        return self.bar.n

    def update(self, frames: int, metrics: Mapping[str, float]) -> None:
        """Advance by ``frames`` and show ``metrics`` (the fields of ``PROGRESS_FIELDS`` present)."""
        self.bar.update(frames)
        for field, (key, fmt) in PROGRESS_FIELDS.items():
            v = metrics.get(key)
            if v is not None and math.isfinite(float(v)):
                self._shown[field] = fmt.format(float(v))
        if self._shown:
            self.bar.set_postfix(self._shown, refresh=True)

    def close(self) -> None:
        self.bar.close()
        for name, level in self._levels.items():
            logging.getLogger(name).setLevel(level)

    def __enter__(self) -> "ProgressBar":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def read_metrics(path: Path) -> dict[str, list[float]]:
    """``metrics.csv`` as column → list of floats (blank cells become NaN)."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    cols = rows[0].keys() if rows else []
    return {c: [float(r[c]) if r[c] != "" else math.nan for r in rows] for c in cols}
