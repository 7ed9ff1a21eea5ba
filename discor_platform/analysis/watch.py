"""``report --watch``: rewrite a report while its runs train, so a sweep of hours can be read
before it ends. Each pass is an ordinary report (runs without an evaluation yet are listed as
skipped); the page reloads itself and says when it was written and how many runs still run."""
from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Callable, List

from discor_platform.analysis.collect import collect

# A sweep's callback writes this into the sweep folder when its last job has ended.
ENDED = "ended"
LIVE_STATUSES = ("running",)


def sweep_folders(paths: List[Path]) -> List[Path]:
    return [Path(p) for p in paths if (Path(p) / "runs.txt").is_file() or (Path(p) / "multirun.yaml").is_file()]


def _ended(paths: List[Path], runs) -> bool:
    """Nothing more will arrive: every sweep folder among the paths has ended, and no run below
    the paths is running (with no sweep folder, the second alone; a sweep between two jobs has
    none running, so a sweep is trusted only by its own word)."""
    if any(not (s / ENDED).is_file() for s in sweep_folders(paths)):
        return False
    return not any(r.status in LIVE_STATUSES for r in runs)


def watch(paths: List[Path], write: Callable[..., Path], every_s: float = 30.0,
          sleep: Callable[[float], None] = time.sleep) -> Path:
    """``write(live=every_s)`` (one report) every ``every_s`` seconds until the runs have ended,
    then ``write(live=None)``, the ordinary report; Ctrl-C ends the watch after that last one."""
    try:
        while True:
            runs, _ = collect(paths)
            if _ended(paths, runs):
                break
            index = write(live=every_s)
            running = sum(r.status in LIVE_STATUSES for r in runs)
            print(f"discor_platform.report: {time.strftime('%H:%M:%S')} {len(runs)} runs, {running} running "
                  f"-> {index} (again in {every_s:g} s; Ctrl-C stops)", file=sys.stderr, flush=True)
            sleep(every_s)
    except KeyboardInterrupt:
        print("discor_platform.report: watch stopped", file=sys.stderr)
    return write(live=None)
