"""Hydra callback: every multirun sweep ends with the report of its own runs, written to
``<sweep dir>/report/index.html``. Jobs record their run directories (one, or one per seed
of seeds=K) in ``<sweep dir>/runs.txt`` (a file, so jobs in other processes or on SLURM
nodes count too)."""
from __future__ import annotations

import json
import os
import socket
import time
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback


class ReportOnMultirunEnd(Callback):
    def __init__(self, enabled: bool = True):
        self.enabled = enabled
        self.sweep_dir = None

    def on_multirun_start(self, config: Any, **kwargs: Any) -> None:
        from discor_platform.analysis.watch import ENDED, LAUNCHER

        self.sweep_dir = Path(str(config.hydra.sweep.dir)).resolve()
        self.sweep_dir.mkdir(parents=True, exist_ok=True)
        (self.sweep_dir / ENDED).unlink(missing_ok=True)  # the same sweep folder again: it runs again
        # report --watch: a sweep whose launcher is gone has ended, however it ended; one only
        # submitted (wait=false) outlives its launcher and never says it has ended.
        submitted = "launcher" in config.hydra and config.hydra.launcher.get("wait", True) is False
        me = {"submitted": True} if submitted else {"pid": os.getpid(), "host": socket.gethostname()}
        (self.sweep_dir / LAUNCHER).write_text(json.dumps(me) + "\n")

    def on_job_start(self, config: Any, **kwargs: Any) -> None:
        from hydra.core.hydra_config import HydraConfig

        hc = HydraConfig.get()
        if hc.mode is None or str(hc.mode) != "RunMode.MULTIRUN":
            return
        sweep_dir = Path(str(hc.sweep.dir)).resolve()
        sweep_dir.mkdir(parents=True, exist_ok=True)
        dirs = [hc.runtime.output_dir]
        if config.get("seeds"):  # seeds=K: the job writes K run directories, not its output dir
            from discor_platform.rundir import seed_dirs, seed_list

            try:
                dirs = seed_dirs(config, hc, seed_list(config))
            except (TypeError, ValueError):  # a bad seeds= value: the job itself refuses it
                pass
        with open(sweep_dir / "runs.txt", "a") as f:
            f.write("".join(str(Path(d).resolve()) + "\n" for d in dirs))

    def on_multirun_end(self, config: Any, **kwargs: Any) -> None:
        if "launcher" in config.hydra and config.hydra.launcher.get("wait", True) is False:
            return  # the jobs were only submitted; the launcher said how to report later
        if self.sweep_dir is not None and self.sweep_dir.is_dir():  # report --watch stops here
            from discor_platform.analysis.watch import ENDED

            (self.sweep_dir / ENDED).write_text(time.strftime("%Y-%m-%dT%H:%M:%S%z") + "\n")
        if not self.enabled or self.sweep_dir is None or not (self.sweep_dir / "runs.txt").is_file():
            return
        from discor_platform.analysis.report import report

        listed = (self.sweep_dir / "runs.txt").read_text().split()
        paths = sorted({Path(p) for p in listed if Path(p, "run.json").is_file()})
        if paths:
            report(paths, self.sweep_dir / "report", title=f"sweep {self.sweep_dir.name}")
