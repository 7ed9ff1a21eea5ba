"""Cost of a learning step (sample -> weights -> agent.update -> observe) for each training
distribution, as a ratio to uniform replay run in the same process; medians of N repeats,
the variants interleaved so drift on a shared machine hits all of them alike.

    python benchmarks/weighting_overhead.py [--repeats 3] [--updates 200]

Settings: SAC on HalfCheetah-v5 sizes (obs 17, act 6; 256x256, batch 256, the paper's
MuJoCo setup); DQN with an MLP on CartPole sizes (obs 4, 2 actions; Dopamine's [512],
batch 32) and the Nature CNN on one Atari-size batch (4x84x84 uint8, 6 actions, batch 32).
Replays hold 50k random transitions. Writes benchmarks/out/weighting_overhead.json.
"""
from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np
import torch
from hydra import compose, initialize_config_dir

from discor_platform.__main__ import config_dir
from discor_platform.agents import make_agent
from discor_platform.config.schema import register
from discor_platform.envs import EnvSpec
from discor_platform.replay.ring import ReplayBuffer
from discor_platform.weighting import learning_step, make_weighting

# Every DQN suite is composed with env=cartpole: its zoo settings (conf/protocol/env_algo) would
# replace algo=dqn's own network, batch and optimiser, which these figures measure.
DQN_OWN = ["algo.hidden_sizes=[512]", "algo.batch_size=32", "algo.optimizer=rmsprop", "algo.lr=2.5e-4"]
SUITES = {
    "sac_halfcheetah": (["sac", "per_sac", "discor_sac"],
                        EnvSpec((17,), "continuous", 6, None, None, ["t"], False, 1000), []),
    "dqn_cartpole_mlp": (["dqn", "per_dqn", "discor_dqn"], EnvSpec((4,), "discrete", 2, None, None, ["t"], False, 500),
                         DQN_OWN),
    "dqn_atari_cnn": (["dqn", "per_dqn", "discor_dqn"],
                      EnvSpec((4, 84, 84), "discrete", 6, None, None, ["t"], False, 27000),
                      DQN_OWN + ["algo.replay_size=5000"]),
}
FILL = 50_000


def build(algo: str, spec: EnvSpec, extra):
    with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
        env = "env=cartpole" if "dqn" in algo else "env=halfcheetah"
        cfg = compose("config", overrides=[f"algo={algo}", env, "algo.replay_size=100000", *extra])
    torch.manual_seed(0)
    device = torch.device("cpu")
    agent = make_agent(cfg.algo, spec, device, cfg.trainer)
    image = len(spec.obs_shape) == 3
    n = min(FILL, cfg.algo.replay_size)
    replay = ReplayBuffer(cfg.algo.replay_size, spec.obs_shape,
                          () if spec.action_type == "discrete" else (spec.action_dim,),
                          np.int64 if spec.action_type == "discrete" else np.float32, np.uint8 if image else np.float32)
    weighting = make_weighting(cfg.algo.weighting, agent, replay, 1_000_000, device)
    rng = np.random.default_rng(0)
    obs = (rng.integers(0, 255, (n, *spec.obs_shape)).astype(np.uint8) if image
           else rng.normal(size=(n, *spec.obs_shape)))
    act = (rng.integers(0, spec.action_dim, n) if spec.action_type == "discrete"
           else rng.uniform(-1, 1, (n, spec.action_dim)))
    replay.add(obs, act, rng.normal(size=n), obs[::-1], (rng.random(n) < 0.01).astype(np.float32), np.full(n, 0.99))
    weighting.on_add(np.arange(n))
    return cfg, agent, weighting, replay, rng


def rate(parts, updates: int) -> float:
    cfg, agent, weighting, replay, rng = parts
    device = torch.device("cpu")

    def step():
        idx = weighting.sample(replay, cfg.algo.batch_size, rng, 1000)
        batch = replay.get(idx, device)
        learning_step(weighting, agent, idx, batch)

    for _ in range(10):
        step()
    t0 = time.perf_counter()
    for _ in range(updates):
        step()
    return updates / (time.perf_counter() - t0)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--updates", type=int, default=200)
    p.add_argument("--suites", nargs="*", default=list(SUITES))
    a = p.parse_args()
    register()
    out = {}
    for suite in a.suites:
        algos, spec, extra = SUITES[suite]
        parts = {algo: build(algo, spec, extra) for algo in algos}
        updates = a.updates if "cnn" not in suite else max(20, a.updates // 8)
        runs = {algo: [] for algo in algos}
        for _ in range(a.repeats):
            for algo in algos:
                runs[algo].append(rate(parts[algo], updates))
        med = {algo: statistics.median(r) for algo, r in runs.items()}
        base = med[algos[0]]
        out[suite] = {algo: {"updates_per_s": round(m, 1), "cost_vs_uniform": round(base / m, 3)}
                      for algo, m in med.items()}
        print(suite, json.dumps(out[suite]), flush=True)
    path = Path(__file__).resolve().parent / "out"
    path.mkdir(exist_ok=True)
    (path / "weighting_overhead.json").write_text(json.dumps({"repeats": a.repeats, "results": out}, indent=2))


if __name__ == "__main__":
    main()
