"""A job of a local parallel sweep runs in a worker process of the sweep (the joblib launcher's
loky workers), and such a worker outlives the sweep when the sweep's process is killed: it
would train on, unseen, beside the user's next command. So each such job watches its parent
and, once it is gone, stops as at SIGTERM (checkpoint, then exit); re-running the sweep
resumes it exactly, and the worker then exits rather than idle for its next task (there is
none: its sweep is gone). A run started from a shell or by SLURM has no such parent to watch."""
from __future__ import annotations

import multiprocessing
import os
import time

CHECK_EVERY_S = 2.0


class ParentWatch:
    def __init__(self, every_s: float = CHECK_EVERY_S):
        self.parent = os.getppid()
        self.every_s = every_s
        self._next = time.monotonic() + every_s
        self.found_gone = False

    def gone(self) -> bool:
        """Has the process that started this one exited (checked at most every ``every_s``)?"""
        now = time.monotonic()
        if now < self._next:
            return False
        self._next = now + self.every_s
        self.found_gone = os.getppid() != self.parent  # an orphan is adopted by init or a subreaper
        return self.found_gone


_watch: ParentWatch | None = None


def watch_if_sweep_worker() -> ParentWatch | None:
    global _watch
    if multiprocessing.current_process().name.startswith("LokyProcess"):
        _watch = ParentWatch()
        return _watch
    return None


def orphaned() -> bool:
    """Did this process's run stop because its sweep had exited?"""
    return _watch is not None and _watch.found_gone
