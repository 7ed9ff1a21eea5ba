"""``report --watch``: rewrite a report while its runs train, so a sweep of hours can be read
before it ends. Each pass is an ordinary report (runs without an evaluation yet are listed as
skipped), written beside the output folder and swapped in whole, so a reload never finds half
a report; the page reloads itself and says when it was written and how many runs still run."""
from __future__ import annotations

import json
import os
import shutil
import socket
import sys
import time
from pathlib import Path
from typing import Callable, List

from discor_platform.analysis.collect import find_run_dirs, run_status

# A sweep's callback writes ENDED into the sweep folder when its last job has ended, and
# LAUNCHER (its process and host) when it starts: a sweep that died without ending is over too.
ENDED = "ended"
LAUNCHER = "launcher.json"
LIVE_STATUSES = ("running",)


def sweep_folders(paths: List[Path]) -> List[Path]:
    return [Path(p) for p in paths if (Path(p) / "runs.txt").is_file() or (Path(p) / "multirun.yaml").is_file()]


def _launcher_alive(sweep: Path) -> bool:
    """Whether the process that launched the sweep still runs (on this host; a launcher on
    another host counts as alive, so its sweep ends only by its own word)."""
    try:
        launcher = json.loads((sweep / LAUNCHER).read_text())
    except (OSError, ValueError):
        return False  # a sweep folder from before the file existed: its runs decide
    if launcher.get("host") != socket.gethostname():
        return True
    try:
        os.kill(int(launcher["pid"]), 0)
    except ProcessLookupError:
        return False
    except (PermissionError, KeyError, ValueError, TypeError):
        return True
    return True


def running(paths: List[Path]) -> int:
    """Runs below the paths that are training now, those without an evaluation yet included."""
    count = 0
    for run in find_run_dirs(paths):
        try:
            info = json.loads((run / "run.json").read_text())
        except (OSError, ValueError):
            continue
        count += run_status(run, info) in LIVE_STATUSES
    return count


def ended(paths: List[Path]) -> bool:
    """Nothing more will arrive: no run below the paths is training, and every sweep folder
    among them has ended or lost its launcher (between two jobs of a sweep none trains)."""
    sweeps = [s for s in sweep_folders(paths) if not (s / ENDED).is_file()]
    return not any(_launcher_alive(s) for s in sweeps) and running(paths) == 0


def swap_in(draft: Path, out: Path) -> None:
    """Replace ``out`` by ``draft``, a sibling folder: two renames, never a half-written folder."""
    old = out.with_name(f".{out.name}.old")
    shutil.rmtree(old, ignore_errors=True)
    if out.exists():
        out.rename(old)
    draft.rename(out)
    shutil.rmtree(old, ignore_errors=True)


def watch(paths: List[Path], out: Path, render: Callable[..., Path], every_s: float = 30.0,
          sleep: Callable[[float], None] = time.sleep) -> Path:
    """``render(folder, live=every_s)`` (one report) every ``every_s`` seconds until ``ended``,
    then ``render(folder, live=None)``, the ordinary report; each is drawn beside ``out`` and
    swapped in. Ctrl-C ends the watch with that last report."""
    out = Path(out)
    draft = out.with_name(f".{out.name}.draft")
    out.parent.mkdir(parents=True, exist_ok=True)

    def once(live):
        shutil.rmtree(draft, ignore_errors=True)
        if out.is_dir():  # what the last pass wrote (a compressed table, ...) is the draft's start
            shutil.copytree(out, draft)
        render(draft, live=live)
        swap_in(draft, out)
        return out / "index.html"

    try:
        while not ended(paths):
            index = once(every_s)
            print(f"discor_platform.report: {time.strftime('%H:%M:%S')} {running(paths)} runs training "
                  f"-> {index} (again in {every_s:g} s; Ctrl-C stops)", file=sys.stderr, flush=True)
            sleep(every_s)
    except KeyboardInterrupt:
        print("discor_platform.report: watch stopped; writing the last report", file=sys.stderr)
    index = once(None)
    print(f"discor_platform.report: last report -> {index}", file=sys.stderr, flush=True)
    return index
