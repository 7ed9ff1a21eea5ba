"""Throughput of the paper's benchmark suites on this machine, next to the raw speed of
their environments measured by the same command, and the memory of a 1M-transition Atari
replay.

    python benchmarks/suites_throughput.py [--repeats 3] [--skip-memory]

- MT10 discor_sac with the MT-SAC protocol (ten envs stepped together, [160] x 8
  networks, batch 1280 balanced over tasks, one update per step of the ten envs) and Pong
  discor_dqn with Dopamine's protocol (Nature CNN, batch 32, one update per 4 agent steps):
  env steps/s and updates/s of the real CLI (train.csv rows after the warm-up), medians of
  N runs, interleaved with N measurements of the raw env speed (random actions, the
  trainer's own env constructors).
- Replay memory: a FrameReplay of 1M transitions filled with 1M synthetic 84x84 frame
  stacks (1000-step episodes): resident memory and the nominal size, against the naive
  (obs, next_obs) store's 2 x 4 frames per transition.
Writes benchmarks/out/suites_throughput.json.
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

ROOT = Path(__file__).resolve().parents[1]
RUNS = {
    "mt10_discor_sac": ["env=mt10", "algo=discor_sac", "trainer.warmup_steps=2000", "trainer.total_steps=4000",
                        "trainer.log_every=500"],
    "pong_discor_dqn": ["env=pong", "algo=discor_dqn", "trainer.warmup_steps=1000", "trainer.total_steps=5000",
                        "trainer.log_every=1000"],
}
COMMON = ["trainer.eval_every=100000000", "trainer.eval_episodes=1", "trainer.checkpoint_every=100000000",
          "trainer.progress_bar=false", "threads=2", "hydra.run.dir=."]


def train_rates(args):
    """(env steps/s, updates/s) after the warm-up, from the run's train.csv."""
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([sys.executable, "-m", "discor_platform", *args, *COMMON], cwd=tmp, check=True,
                       capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=str(ROOT)))
        with open(Path(tmp) / "train.csv") as f:
            rows = [r for r in csv.DictReader(f) if float(r["updates_per_s"]) > 0]
    rows = rows[1:] or rows  # the first learning row mixes warm-up steps in
    return (statistics.median(float(r["env_steps_per_s"]) for r in rows),
            statistics.median(float(r["updates_per_s"]) for r in rows))


def raw_env_rate(name: str, steps: int) -> float:
    from discor_platform.envs import make_train_vector, random_actions, spec_of
    from discor_platform.config.schema import EnvConfig, AtariEnvConfig

    if name.startswith("mt10"):
        cfg = OmegaConf.structured(EnvConfig(name="mt10", suite="metaworld_mt", id="MT10", num_envs=10))
    else:
        cfg = OmegaConf.structured(AtariEnvConfig(name="pong", game="pong"))
    envs = make_train_vector(cfg, 0)
    spec = spec_of(cfg, envs.envs[0])
    rng = np.random.default_rng(0)
    envs.reset(seed=[int(s) for s in range(envs.num_envs)])
    t0 = time.perf_counter()
    n = 0
    while n < steps:
        _, _, term, trunc, _ = envs.step(random_actions(spec, rng, envs.num_envs))
        done = term | trunc
        if done.any():
            envs.reset(seed=[int(s) for s in range(envs.num_envs)], options={"reset_mask": done})
        n += envs.num_envs
    rate = n / (time.perf_counter() - t0)
    envs.close()
    return rate


def rss_bytes() -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    return 0


def replay_memory(n: int = 1_000_000) -> dict:
    from discor_platform.replay.frames import FrameReplay

    before = rss_bytes()
    replay = FrameReplay(n, (4, 84, 84), (), np.int64)
    rng = np.random.default_rng(0)
    pool = rng.integers(1, 255, (4096, 84, 84), dtype=np.uint8)  # frames cycled with a counter stamp
    stack = np.zeros((1, 4, 84, 84), np.uint8)
    t0 = time.perf_counter()
    for t in range(n):
        frame = pool[t % 4096].copy()
        frame[0, :8] = np.frombuffer(np.int64(t).tobytes(), np.uint8)  # distinct frames
        nxt = np.concatenate([stack[:, 1:], frame[None, None]], axis=1)
        replay.add(stack, np.zeros(1, np.int64), np.zeros(1, np.float32), nxt, np.zeros(1, np.float32),
                   np.full(1, 0.99, np.float32))
        stack = nxt if (t + 1) % 1000 else np.zeros_like(stack)
    fill_s = time.perf_counter() - t0
    return {"transitions": n, "rss_gb": (rss_bytes() - before) / 1e9, "nominal_gb": replay.memory_bytes() / 1e9,
            "naive_gb": n * 2 * 4 * 84 * 84 / 1e9, "fill_s": fill_s, "add_us": 1e6 * fill_s / n}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--skip-memory", action="store_true")
    args = parser.parse_args()
    out = {}
    for name, run_args in RUNS.items():
        train, raw = [], []
        for _ in range(args.repeats):  # interleaved: drift on a shared machine hits both alike
            raw.append(raw_env_rate(name, 3000))
            train.append(train_rates(run_args))
        env_rate, upd_rate = statistics.median(t[0] for t in train), statistics.median(t[1] for t in train)
        out[name] = {"raw_env_steps_per_s": statistics.median(raw), "train_env_steps_per_s": env_rate,
                     "train_updates_per_s": upd_rate, "repeats": args.repeats,
                     "raw_runs": raw, "train_runs": train}
        print(f"{name}: raw env {out[name]['raw_env_steps_per_s']:.0f} steps/s; training {env_rate:.1f} env steps/s, "
              f"{upd_rate:.2f} updates/s (medians of {args.repeats})", flush=True)
    if not args.skip_memory:
        out["atari_replay_1m"] = mem = replay_memory()
        print(f"Atari replay, 1M transitions: {mem['rss_gb']:.2f} GB resident ({mem['nominal_gb']:.2f} GB nominal; "
              f"naive store {mem['naive_gb']:.1f} GB); {mem['add_us']:.0f} us per add", flush=True)
    path = ROOT / "benchmarks" / "out" / "suites_throughput.json"
    path.parent.mkdir(exist_ok=True)
    path.write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
