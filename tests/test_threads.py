"""A run's torch threads leave out the cores other processes keep busy (threads.py): two
runs spinning 2 threads each on 2 cores slow each other many times over."""
import json
import os
import subprocess
import sys
import time
import types

import pytest
import torch

from conftest import cli, run_dirs
from discor_platform import threads
from conftest import _start, _wait_for_checkpoint


def test_busy_cores_sums_each_cpus_busy_fraction():
    # /proc/stat fields per CPU: user nice system idle iowait irq softirq steal
    snaps = iter([
        {0: (100, 200), 1: (50, 200), 2: (0, 100)},
        # cpu0: 90 busy of 100 -> 0.9; cpu1: 30 of 120 -> 0.25; cpu2 is not ours
        {0: (190, 300), 1: (80, 320), 2: (100, 200)},
    ])
    busy = threads.busy_cores([0, 1], window_s=0.0, sample=lambda: next(snaps))
    assert busy == pytest.approx(0.9 + 0.25)


def test_cpu_times_cover_the_cpus_this_process_may_use():
    sample = threads._cpu_times()
    if not sample:
        pytest.skip("no /proc/stat on this platform")
    assert set(os.sched_getaffinity(0)) <= set(sample)
    assert all(0 <= busy <= total and total > 0 for busy, total in sample.values())


@pytest.mark.parametrize("busy, n, free", [(0.0, 2, 2), (0.7, 2, 2), (0.75, 2, 1), (1.0, 2, 1), (2.0, 2, 1),
                                           (3.2, 8, 5), (7.9, 8, 1)])
def test_a_core_is_taken_when_others_keep_it_three_quarters_busy(busy, n, free):
    assert threads.free_cores(busy, n) == free


AUTO = ["experiment=smoke", "trainer.progress_bar=false"]  # no threads=: the run chooses


@pytest.fixture
def spinner():
    """A process keeping one core busy, as another user's run would."""
    if threads.cores() < 2:
        pytest.skip("needs 2 cores")
    proc = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    yield proc
    proc.kill()
    proc.wait()


def test_a_run_beside_a_busy_process_leaves_it_its_core_and_keeps_its_threads_on_resume(tmp_path, spinner):
    args = AUTO + ["trainer.total_steps=3000", "trainer.checkpoint_every=100"]
    proc = _start(tmp_path, args)
    _wait_for_checkpoint(tmp_path, proc)
    proc.kill()
    out, _ = proc.communicate()
    n = threads.cores()
    assert f"of the {n} cores this run may use busy; torch uses {n - 1} thread" in out, out
    (run,) = run_dirs(tmp_path)
    assert json.loads((run / "run.json").read_text())["torch_threads"] == n - 1
    # the busy process ends; the resumed run keeps the threads its numbers were made with
    spinner.kill()
    spinner.wait()
    res = cli(args, tmp_path)
    assert "resuming" in res.stdout and "cores this run may use busy" not in res.stdout
    info = json.loads((run / "run.json").read_text())
    assert info["status"] == "finished" and info["torch_threads"] == n - 1


def test_threads_given_win_over_the_busy_cores(tmp_path, spinner):
    res = cli(AUTO + ["trainer.total_steps=200", "threads=2"], tmp_path)
    assert "cores this run may use busy" not in res.stdout
    (run,) = run_dirs(tmp_path)
    assert json.loads((run / "run.json").read_text())["torch_threads"] == 2


# ---- the governor: threads that follow the load while a run trains ----------------------
class Load:
    """A scripted /proc/stat (2 CPUs) and this process's CPU time: each period, the CPUs'
    busy fractions and the cores this process itself used."""

    def __init__(self):
        self.t, self.own, self.jiffies = 0.0, 0.0, {0: [0, 0], 1: [0, 0]}
        self.set_to = []

    def sample(self):
        return {c: tuple(v) for c, v in self.jiffies.items()}

    def period(self, busy0, busy1, own, seconds=2.0):
        for c, busy in ((0, busy0), (1, busy1)):
            self.jiffies[c][0] += int(busy * 100)
            self.jiffies[c][1] += 100
        self.own += own * seconds
        self.t += seconds


def _governor(load, threads_now=2):
    return threads.Governor(threads_now, [0, 1], period_s=2.0, sample=load.sample, own_cpu_s=lambda: load.own,
                            clock=lambda: load.t, set_threads=load.set_to.append)


def test_governor_gives_a_core_to_a_process_that_starts_and_takes_it_back_when_it_ends():
    load = Load()
    g = _governor(load)
    for _ in range(3):  # alone: both cores ours
        load.period(0.95, 0.95, own=1.9)
        g.tick()
    assert g.threads == 2 and load.set_to == []
    # a 1-thread process starts: the cores are saturated and it gets 2 - 1.33 = 0.67 of one
    load.period(1.0, 1.0, own=1.33)
    g.tick()
    assert g.threads == 2  # seen once: not yet
    load.period(1.0, 1.0, own=1.33)
    g.tick()
    assert g.threads == 1 and load.set_to == [1]
    for _ in range(3):  # 1 thread each: others use 1.0, still saturated: stay
        load.period(1.0, 1.0, own=1.0)
        g.tick()
    assert load.set_to == [1]
    # it ends: 1.05 busy, all ours: the core comes back after two checks
    load.period(1.0, 0.05, own=1.0)
    g.tick()
    load.period(1.0, 0.05, own=1.0)
    g.tick()
    assert g.threads == 2 and load.set_to == [1, 2]


def test_governor_ignores_one_busy_moment_and_checks_only_once_a_period():
    load = Load()
    g = _governor(load)
    load.period(1.0, 1.0, own=1.0)  # another process busy for one period
    g.tick()
    load.period(0.95, 0.95, own=1.9)
    g.tick()
    load.period(0.95, 0.95, own=1.9)
    g.tick()
    assert g.threads == 2 and load.set_to == []
    # a period that has not passed reads nothing
    calls = []
    g.sample = lambda: calls.append(1) or load.sample()
    load.t += 1.0
    g.tick()
    assert calls == []


@pytest.mark.parametrize("total, own, want", [(1.9, 1.9, 2), (1.2, 0.9, 2), (2.0, 1.4, 1), (2.0, 1.0, 1),
                                              (2.0, 0.4, 1), (1.5, 0.5, 1)])
def test_governor_counts_what_others_use_and_what_they_are_held_back_from(total, own, want):
    # not saturated: others take a core at >= 0.75 busy (1.5 - 0.5 = 1.0); saturated (>= 1.75
    # of 2): at >= 0.5 (2.0 - 1.4 = 0.6: they would use a whole core if we let them)
    assert _governor(Load()).wanted(total, own) == want


def test_allocated_threads_and_deterministic_convolutional_runs_are_not_governed():
    from omegaconf import OmegaConf

    from discor_platform.agents.networks import PerActionNet

    hydra_cfg = OmegaConf.create({"launcher": {}})

    def cfg(**kw):
        return OmegaConf.create({"threads": 0, "deterministic": True, **kw})

    mlp = types.SimpleNamespace(q=torch.nn.Linear(2, 2))
    cnn = types.SimpleNamespace(q=PerActionNet((4, 84, 84), 6, [512]))
    assert isinstance(threads.governor_for(cfg(), hydra_cfg, 2, mlp), threads.Governor)
    assert threads.governor_for(cfg(), hydra_cfg, 2, cnn) is None
    assert isinstance(threads.governor_for(cfg(deterministic=False), hydra_cfg, 2, cnn), threads.Governor)
    assert threads.governor_for(cfg(threads=2), hydra_cfg, 2, mlp) is None
    assert threads.governor_for(cfg(), OmegaConf.create({"launcher": {"n_jobs": 2}}), 2, mlp) is None


@pytest.mark.parametrize("args", [
    ["env=halfcheetah", "algo=discor_sac", "trainer.warmup_steps=1000", "trainer.total_steps=1300"],
    pytest.param(["env=cartpole", "algo=per_dqn", "trainer.warmup_steps=500", "trainer.total_steps=1700"],
                 marks=pytest.mark.slow),
], ids=["discor_sac", "per_dqn"])
def test_mlp_agents_compute_the_same_bits_with_1_or_2_threads(tmp_path, args):
    """Why the governor may change an MLP run's threads while it trains (256x256, batch 256:
    sizes where torch and MKL do split the work over threads)."""
    if threads.cores() < 2:
        pytest.skip("needs 2 cores")
    from conftest import _assert_same_tree, _final

    common = AUTO + args + ["algo.hidden_sizes=[256,256]", "algo.batch_size=256", "trainer.eval_episodes=1",
                            "trainer.eval_every=100000", "trainer.checkpoint_every=100000"]
    for n in (1, 2):
        (tmp_path / str(n)).mkdir()
        cli(common + [f"threads={n}"], tmp_path / str(n))
    (one,), (two,) = run_dirs(tmp_path / "1"), run_dirs(tmp_path / "2")
    assert json.loads((two / "run.json").read_text())["torch_threads"] == 2
    for key in ("agent", "weighting"):
        _assert_same_tree(_final(one)[1][key], _final(two)[1][key], key)


def test_a_training_run_gives_a_core_to_a_process_started_beside_it(tmp_path):
    if threads.cores() != 2:
        pytest.skip("written for the 2-core machines of this project")
    args = AUTO + ["deterministic=false", "trainer.total_steps=100000", "trainer.log_every=100",
                   "trainer.checkpoint_every=100"]
    proc = _start(tmp_path, args)
    spinner = None
    try:
        _wait_for_checkpoint(tmp_path, proc)
        spinner = subprocess.Popen([sys.executable, "-c", "while True: pass"])
        (run,) = run_dirs(tmp_path)
        t0 = time.time()
        while time.time() - t0 < 60 and "1" not in _threads_logged(run):
            time.sleep(0.5)
    finally:
        proc.kill()
        if spinner is not None:
            spinner.kill()
            spinner.wait()
    out, _ = proc.communicate()
    logged = _threads_logged(run)
    assert logged[0] == "2" and "1" in logged, logged
    assert logged[logged.index("1"):] == ["1"] * (len(logged) - logged.index("1"))
    assert "torch threads 2 -> 1" in out, out


def _threads_logged(run):
    import csv

    with open(run / "train.csv") as f:
        return [r["torch_threads"] for r in csv.DictReader(f)]
