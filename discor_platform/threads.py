"""How many torch threads a run uses: the cores others leave free when it starts, and
(Governor) following the load while it trains, because torch's threads spin while they wait
and oversubscribed runs slow each other many times over (benchmarks/README.md, busy_cores.py)."""
from __future__ import annotations

import os
import time
from typing import Callable, Dict, Iterable, Optional

import torch


def _cpus() -> list:
    """The CPUs this process may run on (its affinity mask: taskset, cgroup cpusets)."""
    try:
        return sorted(os.sched_getaffinity(0))
    except AttributeError:  # not Linux: no per-CPU load either
        return []


def cores() -> int:
    return len(_cpus()) or os.cpu_count() or 1


def _cpu_times() -> Dict[int, tuple]:
    """Per-CPU (busy, total) jiffies from /proc/stat; empty where there is none."""
    try:
        with open("/proc/stat") as f:
            lines = f.read().splitlines()
    except OSError:
        return {}
    out = {}
    for line in lines:
        name, *fields = line.split()
        if not (name.startswith("cpu") and name[3:].isdigit()):
            continue
        user, nice, system, idle, iowait, irq, softirq, steal = (int(x) for x in fields[:8])
        # busy = work some process is doing there (guest time is inside user); steal is the
        # hypervisor's, not a process this run could give the core back to.
        out[int(name[3:])] = (user + nice + system + irq + softirq, user + nice + system + idle + iowait + irq
                              + softirq + steal)
    return out


def _busy_between(before: Dict[int, tuple], after: Dict[int, tuple], cpus: Iterable[int]) -> float:
    """The sum of ``cpus``' busy fractions between two _cpu_times samples."""
    busy = 0.0
    for cpu in cpus:
        if cpu in before and cpu in after:
            d_busy, d_total = (a - b for a, b in zip(after[cpu], before[cpu]))
            busy += d_busy / d_total if d_total > 0 else 0.0
    return busy


def busy_cores(cpus: Iterable[int], window_s: float = 0.25,
               sample: Callable[[], Dict[int, tuple]] = _cpu_times) -> float:
    """How many of ``cpus`` other processes kept busy over the next ``window_s`` seconds (this
    process sleeps meanwhile): the sum of the CPUs' busy fractions."""
    before = sample()
    time.sleep(window_s)
    return _busy_between(before, sample(), cpus)


def free_cores(busy: float, n_cores: int) -> int:
    """Cores left to this run: a core counts as taken when others keep it >= 75% busy."""
    return max(1, n_cores - int(busy + 0.25))


def _allocated(cfg, hydra_cfg) -> Optional[int]:
    """The threads the configuration or the launcher gives the job, if any: threads=N, a SLURM
    allocation, or cores // n_jobs for a parallel local sweep."""
    if cfg.threads:
        return int(cfg.threads)
    if os.environ.get("SLURM_CPUS_PER_TASK"):
        return int(os.environ["SLURM_CPUS_PER_TASK"])
    n_jobs = hydra_cfg.launcher.get("n_jobs") if "launcher" in hydra_cfg else None
    if n_jobs and int(n_jobs) > 0:
        return max(1, cores() // int(n_jobs))
    return None


def _convolutional(agent) -> bool:
    return any(isinstance(m, torch.nn.modules.conv._ConvNd) for v in vars(agent).values()
               if isinstance(v, torch.nn.Module) for m in v.modules())


def governor_for(cfg, hydra_cfg, n_threads: int, agent) -> Optional["Governor"]:
    """A Governor for a run that chose its threads from the load, unless its numbers could
    depend on the thread count: convolutions round differently with another count (~1e-7 in
    a Pong smoke run), so a convolutional agent follows the load only with deterministic=false.
    The MLP agents' updates give the same bits with 1 or 2 threads (tests/test_threads.py)."""
    cpus = _cpus()
    if _allocated(cfg, hydra_cfg) is not None or not cpus or (cfg.deterministic and _convolutional(agent)):
        return None
    return Governor(n_threads, cpus)


def _own_cpu_s() -> float:
    t = os.times()
    return t.user + t.system


class Governor:
    """Re-chooses a training run's torch threads every ``period_s`` while other processes
    start and end on its cores (for the runs whose numbers do not depend on it: governor_for).

    Others' CPU time is the cores' busy time minus this process's own. While the cores are
    saturated, others get less than they ask for (our threads take their share), so there
    any other use of half a core or more counts as a core they need. A change must be seen
    on two checks in a row: one busy moment does not move it."""

    def __init__(self, threads: int, cpus, period_s: float = 2.0, sample=_cpu_times, own_cpu_s=_own_cpu_s,
                 clock=time.monotonic, set_threads=None):
        self.threads, self.cpus = threads, list(cpus)
        self.n = len(self.cpus)
        self.period_s, self.sample, self.own_cpu_s, self.clock = period_s, sample, own_cpu_s, clock
        self.set_threads = set_threads or torch.set_num_threads
        self._pending = None
        self._mark()

    def _mark(self) -> None:
        self._t, self._stat, self._own = self.clock(), self.sample(), self.own_cpu_s()

    def wanted(self, total_busy: float, own: float) -> int:
        others = max(0.0, total_busy - own)
        if total_busy >= self.n - 0.25 and others >= 0.5:  # saturated: others are held back
            return max(1, self.n - int(others + 0.5))
        return free_cores(others, self.n)

    def tick(self) -> None:
        """Cheap unless a period has passed (called every loop iteration)."""
        if self.clock() - self._t < self.period_s:
            return
        t0, stat0, own0 = self._t, self._stat, self._own
        self._mark()
        wall = self._t - t0
        total = _busy_between(stat0, self._stat, self.cpus)
        own = (self._own - own0) / wall if wall > 0 else 0.0
        want = self.wanted(total, own)
        if want == self.threads:
            self._pending = None
        elif want == self._pending:
            print(f"discor_platform: other processes keep {max(0.0, total - own):.1f} of the {self.n} cores busy; "
                  f"torch threads {self.threads} -> {want}", flush=True)
            self.threads, self._pending = want, None
            self.set_threads(want)
        else:
            self._pending = want


def choose(cfg, hydra_cfg, previous: Optional[int] = None) -> int:
    """torch threads: what the configuration or launcher allocates (_allocated), else the
    cores this process may use that other processes are not keeping busy. A resumed run keeps
    the threads it started with (``previous``, from its run.json): convolutions round
    differently with another count, and a resumed run ends as the uninterrupted one."""
    allocated = _allocated(cfg, hydra_cfg)
    if allocated is not None:
        return allocated
    n = cores()
    if previous and int(previous) <= n:
        return int(previous)
    cpus = _cpus()
    if not cpus:
        return n
    busy = busy_cores(cpus)
    threads = free_cores(busy, n)
    if threads < n:
        print(f"discor_platform: other processes keep {busy:.1f} of the {n} cores this run may use busy; "
              f"torch uses {threads} thread{'s' if threads > 1 else ''} (threads=N to choose)", flush=True)
    return threads
