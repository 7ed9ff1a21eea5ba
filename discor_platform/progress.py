"""What a run with its progress bar off, and a sweep, say while they work: one line per
evaluation (at most one per SAY_EVERY_S seconds), and "sweep job k of N" with an estimate of
the sweep's time left. A sweep's size and start reach its jobs through the environment (the
pre-check counts the jobs in the process that launches them; local and SLURM workers inherit it)."""
from __future__ import annotations

import os
import sys
import time

SAY_EVERY_S = 30.0
SWEEP_JOBS, SWEEP_START = "DISCOR_SWEEP_JOBS", "DISCOR_SWEEP_START"


def duration(seconds: float) -> str:
    seconds = int(round(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h} h {m:02d} min" if h else f"{m} min {s:02d} s" if m else f"{s} s"


class EvaluationLines:
    """One line per evaluation of a run whose bar is off: step, return, speed and time left."""

    def __init__(self, run_dir, total_steps: int, every_s: float = SAY_EVERY_S):
        self.where, self.total, self.every_s = os.path.relpath(run_dir), int(total_steps), every_s
        self._start = None  # (time, step) of this process's first evaluation
        self._last_said = float("-inf")

    def __call__(self, step: int, value: float, metric: str = "return") -> None:
        now = time.monotonic()
        if self._start is None:
            self._start = (now, step)
        if now - self._last_said < self.every_s and step < self.total:
            return
        self._last_said = now
        t0, s0 = self._start
        rate = (step - s0) / (now - t0) if now > t0 and step > s0 else None
        left = (f", {rate:,.0f} steps/s, about {duration((self.total - step) / rate)} to go"
                if rate and step < self.total else "")
        print(f"discor_platform: {self.where}: step {step:,} of {self.total:,}, evaluation {metric} {value:.4g}{left}",
              file=sys.stderr, flush=True)


def announce_sweep(n_jobs: int, environ=os.environ) -> None:
    environ[SWEEP_JOBS], environ[SWEEP_START] = str(n_jobs), repr(time.time())


def say_sweep_job(job_num: int, environ=os.environ) -> None:
    """``job_num``: Hydra's 0-based job number. The time left assumes the jobs done so far are typical."""
    if SWEEP_JOBS not in environ:
        return
    n, k = int(environ[SWEEP_JOBS]), job_num + 1
    elapsed = time.time() - float(environ[SWEEP_START])
    left = f"; about {duration(elapsed / (k - 1) * (n - k + 1))} left" if k > 1 and elapsed > 0 else ""
    print(f"discor_platform: sweep job {k} of {n}, {duration(elapsed)} since the sweep began{left}",
          file=sys.stderr, flush=True)
