import csv
import json
import os
import random
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
import torch
import yaml

# Small, fast settings for end-to-end runs of the real CLI.
TINY = ["experiment=smoke", "trainer.progress_bar=false", "threads=1"]


def cli(args, cwd, timeout=300, env=None, check=True):
    """Run `python -m discor_platform` as a user would, in its own working directory."""
    full_env = dict(os.environ, WANDB_MODE="offline", WANDB_SILENT="true", **(env or {}))
    proc = subprocess.run([sys.executable, "-m", "discor_platform", *args], cwd=cwd, env=full_env,
                          capture_output=True, text=True, timeout=timeout)
    if check and proc.returncode != 0:
        raise AssertionError(f"exit {proc.returncode}\nstdout:\n{proc.stdout}\nstderr:\n{proc.stderr}")
    return proc


def run_dirs(cwd: Path):
    return sorted(p.parent for p in Path(cwd, "results", "runs").rglob("run.json"))


@pytest.fixture
def workdir(tmp_path):
    return tmp_path


# ---- helpers shared by several test files ----------------------------------------------
def _final(run_dir: Path):
    """(step, state) of a run's last checkpoint."""
    from discor_platform.checkpoint import Checkpointer

    return Checkpointer(run_dir / "checkpoints", 1).load_latest()


def _assert_same_tree(a, b, path="agent"):
    if isinstance(a, torch.Tensor):
        assert torch.equal(a, b), path
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            _assert_same_tree(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, (list, tuple)):
        for i, (x, y) in enumerate(zip(a, b)):
            _assert_same_tree(x, y, f"{path}[{i}]")
    else:
        assert a == b, path


def _train_rows(run_dir: Path):
    with open(run_dir / "train.csv") as f:
        return [{k: v for k, v in r.items() if not k.endswith("_per_s")} for r in csv.DictReader(f)]


def _start(cwd, args):
    env = dict(os.environ, WANDB_MODE="offline")
    return subprocess.Popen([sys.executable, "-m", "discor_platform", *args], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for_checkpoint(cwd, proc, timeout=120):
    t0 = time.time()
    while time.time() - t0 < timeout:
        if list(Path(cwd).rglob("checkpoints/step_*/COMPLETE")):
            return
        if proc.poll() is not None:
            raise AssertionError(f"run ended before its first checkpoint: {proc.communicate()}")
        time.sleep(0.05)
    raise AssertionError("no checkpoint appeared")


def _reference_and_killed(tmp_path, args, max_delay):
    """An uninterrupted run and one SIGKILLed at a random point after its first
    checkpoint, then resumed; returns their run directories."""
    ref_cwd, cwd = tmp_path / "ref", tmp_path / "killed"
    ref_cwd.mkdir(), cwd.mkdir()
    # The reference runs beside the killed run (one torch thread each: the 2 cores).
    assert any(a == "threads=1" for a in args) or "+debug=smoke" in args, "resume tests run with threads=1"
    ref_proc = _start(ref_cwd, args)
    proc = _start(cwd, args)
    _wait_for_checkpoint(cwd, proc)
    time.sleep(random.uniform(0.0, max_delay))
    assert proc.poll() is None, "the run ended before the kill: make it longer"
    proc.kill()
    proc.communicate()
    assert "resuming" in cli(args, cwd).stdout
    out, err = ref_proc.communicate(timeout=600)
    assert ref_proc.returncode == 0, err[-3000:]
    (ref,), (run,) = run_dirs(ref_cwd), run_dirs(cwd)
    assert (run / "eval.csv").read_text() == (ref / "eval.csv").read_text()
    assert _train_rows(run) == _train_rows(ref)
    return ref, run


def make_run(root: Path, env="pendulum", algo="sac", seed=0, values=(0.0, 1.0), steps=None, status="finished",
             lr=3e-4, suite="classic", success=None, episodes=5):
    d = root / env / f"{algo}-{lr}" / f"seed{seed}"
    (d / ".hydra").mkdir(parents=True)
    cfg = {"seed": seed, "device": "cpu", "threads": 0, "deterministic": True, "experiment": "synthetic",
           "algo": {"name": algo.replace("discor_", "").replace("per_", ""), "critic_lr": lr,
                    "weighting": {"name": "discor" if "discor" in algo else "uniform"}},
           "env": {"name": env, "suite": suite}, "trainer": {"total_steps": 100}, "logger": {"name": "csv"}}
    (d / ".hydra" / "config.yaml").write_text(yaml.safe_dump(cfg))
    (d / "run.json").write_text(json.dumps({"status": status, "env": env, "algo": algo, "seed": seed}))
    steps = steps or list(range(0, 10 * len(values), 10))
    pd.DataFrame({"step": steps, "task": env, "episodes": episodes, "return_mean": values, "return_std": 0.0,
                  "success_rate": "" if success is None else success}).to_csv(d / "eval.csv", index=False)
    return d


# ---- shared by the exact-mode tests (test_tabular_fqi.py, test_error_tracking.py) ----
def chain_mdp():
    """3 states, a=0 stays, a=1 moves right (state 2 stays); one reward at (2, 1)."""
    import numpy as np

    from discor_platform.tabular.mdp import from_next_state

    nxt = np.array([[0, 1], [1, 2], [2, 2]])
    R = np.zeros((3, 2))
    R[2, 1] = 1.0
    return from_next_state("chain", nxt, R, np.eye(3, dtype=np.float32), np.array([1.0, 0, 0]), horizon=4)


class FixedAgent:
    """Stands in for FQI: a Q table we choose."""
    def __init__(self, Q, gamma, alpha):
        import numpy as np

        self.Q, self.gamma, self.temperature = np.asarray(Q, float), gamma, alpha

    def q_table(self, features=None):
        return self.Q


def stack_batches(batches):
    """K single-seed batches as one fused batch (a leading seed axis)."""
    return {k: torch.stack([b[k] for b in batches]) for k in batches[0]}


def plugin(tmp_path, module: str, source: str, group: str, option: str, yaml_text: str):
    """A plug-in from outside the package: ``module``.py and <conf>/<group>/<option>.yaml under
    tmp_path/plugin; returns the CLI overrides choosing it and the environment putting it on the path."""
    import os

    conf = tmp_path / "plugin" / "conf" / group
    conf.mkdir(parents=True)
    (tmp_path / "plugin" / f"{module}.py").write_text(source)
    (conf / f"{option}.yaml").write_text(yaml_text)
    env = {"PYTHONPATH": os.pathsep.join([str(tmp_path / "plugin"), os.environ.get("PYTHONPATH", "")])}
    return [f"hydra.searchpath=[file://{tmp_path / 'plugin' / 'conf'}]", f"{group}={option}"], env
