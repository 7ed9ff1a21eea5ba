"""The learning step alone (sample -> weights -> update -> observe), SAC / PER-SAC / DisCor-SAC
on HalfCheetah-v5 sizes (obs 17, act 6, 256x256, batch 256, 50k random transitions), for each
way of running it, as a ratio to the eager fp32 single-seed step run in the same process:

  eager fp32 | eager bf16 | compile fp32 | compile bf16 | K seeds fused (fp32, bf16)
  | the replay on the learner's device (replay/device.py), one seed and K fused

For fused runs the figure is seed-updates/s (K x fused steps/s). Variants are interleaved
over N repeats and the medians reported; torch.compile's first-call time is reported too.

    python benchmarks/update_speed.py [--algos sac discor_sac] [--seeds 4] [--repeats 3] [--threads 2]
                                      [--device cuda]

Writes benchmarks/out/update_speed_<device>.json.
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
from discor_platform.replay.device import DeviceReplay
from discor_platform.lane import set_determinism
from discor_platform.replay.ring import ReplayBuffer
from discor_platform.weighting import learning_step, make_weighting, per_seed_update

SPEC = EnvSpec((17,), "continuous", 6, None, None, ["t"], False, 1000)
FILL = 50_000
DEVICE = torch.device("cpu")  # --device


def _lane(cfg, seed: int, precision: str, compile_: bool, device_replay: bool = False):
    torch.manual_seed(seed)
    agent = make_agent(cfg.algo, SPEC, DEVICE, cfg.trainer, None, precision, compile_)
    replay = ReplayBuffer(cfg.algo.replay_size, SPEC.obs_shape, (6,), np.float32, np.float32)
    if device_replay:
        replay = DeviceReplay(replay, DEVICE, seed)
    weighting = make_weighting(cfg.algo.weighting, agent, replay, 1_000_000, DEVICE)
    rng = np.random.default_rng(seed)
    obs = rng.normal(size=(FILL, 17))
    replay.add(obs, rng.uniform(-1, 1, (FILL, 6)), rng.normal(size=FILL), obs[::-1],
               (rng.random(FILL) < 0.01).astype(np.float32), np.full(FILL, 0.99))
    weighting.on_add(np.arange(FILL))
    return agent, weighting, replay, rng


def build(algo: str, precision: str, compile_: bool, seeds: int, device_replay: bool = False, overrides=()):
    """A step function doing one learning step (of all seeds when seeds > 1)."""
    with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
        cfg = compose("config", overrides=[f"algo={algo}", "env=halfcheetah", "algo.replay_size=100000",
                                           *overrides])
    bs = cfg.algo.batch_size
    if seeds == 1:
        agent, weighting, replay, rng = _lane(cfg, 0, precision, compile_, device_replay)

        def step():
            idx = weighting.sample(replay, bs, rng, 1000)
            batch = replay.get(idx, DEVICE)
            learning_step(weighting, agent, idx, batch)
        return step, 1

    lanes = [_lane(cfg, s, precision, compile_, device_replay) for s in range(seeds)]
    agent = type(lanes[0][0]).fuse([lane[0] for lane in lanes])
    ws = [lane[1] for lane in lanes]
    fuse = getattr(type(ws[0]), "fuse", None)
    fused_w = fuse(ws, agent) if fuse else None

    def step():
        idx = [w.sample(r, bs, g, 1000) for _, w, r, g in lanes]
        batches = [r.get(i, DEVICE) for (_, _, r, _), i in zip(lanes, idx)]
        batch = {k: torch.stack([b[k] for b in batches]) for k in batches[0]}
        if fused_w is not None:
            learning_step(fused_w, agent, None, batch)
        else:
            # online_loop.OnlineLoop._learn's per-seed path: each seed's weights, one fused update
            info, _, carries = per_seed_update(ws, [lane[0] for lane in lanes], agent, idx, batches, batch)
            for k, ((a, lw, _, _), i, b) in enumerate(zip(lanes, idx, batches)):
                lw.observe(i, b, {n: v[k] for n, v in info.items()}, a, carries[k])
    return step, seeds


def _sync() -> None:
    if DEVICE.type == "cuda":  # kernels run asynchronously: wait for them before reading the clock
        torch.cuda.synchronize()


def timed(step, n: int) -> float:
    _sync()
    t0 = time.perf_counter()
    for _ in range(n):
        step()
    _sync()
    return (time.perf_counter() - t0) / n


def main() -> None:
    p = argparse.ArgumentParser()
    # HalfCheetah's continuous sizes: the SAC family only (a DQN needs discrete actions)
    p.add_argument("--algos", nargs="*", default=["sac", "per_sac", "discor_sac"],
                   choices=["sac", "per_sac", "discor_sac"])
    p.add_argument("--seeds", type=int, default=4)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--updates", type=int, default=150)
    p.add_argument("--threads", type=int, default=0, help="torch threads (0: torch's default)")
    p.add_argument("--no-compile", action="store_true", help="skip the torch.compile variants")
    p.add_argument("--device", default="cpu", help="cpu | cuda (the GPU measurement)")
    a = p.parse_args()
    global DEVICE
    DEVICE = torch.device(a.device)
    register()
    set_determinism(True)  # as a run with the default config
    if a.threads:
        torch.set_num_threads(a.threads)
    # (name, precision, compile, seeds, replay on the learner's device)
    variants = [("eager_fp32", "fp32", False, 1, False), ("eager_bf16", "bf16", False, 1, False)]
    if not a.no_compile:
        variants += [("compile_fp32", "fp32", True, 1, False), ("compile_bf16", "bf16", True, 1, False)]
    variants += [(f"fused{a.seeds}_fp32", "fp32", False, a.seeds, False),
                 (f"fused{a.seeds}_bf16", "bf16", False, a.seeds, False)]
    if not a.no_compile:
        variants += [(f"fused{a.seeds}_bf16_compile", "bf16", True, a.seeds, False)]
    variants += [("device_replay_fp32", "fp32", False, 1, True),
                 (f"fused{a.seeds}_bf16_device_replay", "bf16", False, a.seeds, True)]
    out = {"device": str(DEVICE), "threads": torch.get_num_threads(), "repeats": a.repeats, "results": {}}
    for algo in a.algos:
        steps, first_call = {}, {}
        for name, precision, compile_, seeds, device_replay in variants:
            step, k = build(algo, precision, compile_, seeds, device_replay)
            _sync()
            t0 = time.perf_counter()
            step()
            _sync()
            first_call[name] = time.perf_counter() - t0  # includes torch.compile's compile time
            for _ in range(10):
                step()
            steps[name] = (step, k)
        rates = {name: [] for name in steps}
        for _ in range(a.repeats):
            for name, (step, k) in steps.items():
                rates[name].append(k / timed(step, a.updates))
        med = {name: statistics.median(r) for name, r in rates.items()}
        base = med["eager_fp32"]
        out["results"][algo] = {name: {"seed_updates_per_s": round(m, 1), "speedup": round(m / base, 3),
                                       "first_call_s": round(first_call[name], 2)} for name, m in med.items()}
        print(algo, json.dumps(out["results"][algo]), flush=True)
    path = Path(__file__).resolve().parent / "out"
    path.mkdir(exist_ok=True)
    (path / f"update_speed_{DEVICE.type}.json").write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
