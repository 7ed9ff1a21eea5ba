"""What the robustness survey's parts share: the tiny run they start and the way they call the CLI."""
from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TINY = ["experiment=smoke", "trainer.progress_bar=false", "threads=1"]
RESUME_ARGS = TINY + ["trainer.total_steps=1200", "trainer.eval_every=300", "trainer.checkpoint_every=100",
                      "trainer.warmup_steps=100", "trainer.eval_episodes=2", "env.num_envs=2",
                      "env.reward_noise_std=0.5", "seed=7"]


def _cli(args, cwd, timeout=600):
    env = dict(os.environ, WANDB_MODE="offline", WANDB_SILENT="true")
    return subprocess.run([sys.executable, "-m", "discor_platform", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout)


def _train_rows(run_dir: Path):
    with open(run_dir / "train.csv") as f:
        return [{k: v for k, v in r.items() if not k.endswith("_per_s")} for r in csv.DictReader(f)]


def _run_dir(cwd: Path) -> Path:
    (found,) = [p.parent for p in cwd.rglob("run.json")]
    return found

