"""What the divergence check costs (loop.first_non_finite, run once per log window): the walk
over a SAC / DisCor-SAC agent's state at HalfCheetah sizes (256x256) against one learning
step, both timed in this process; the check's share of a window is its time over
log_every x the step's time.

    python benchmarks/divergence_check.py [--repeats 7] [--log-every 1000]
"""
from __future__ import annotations

import argparse
import statistics
import time

import torch
from hydra import compose, initialize_config_dir

import update_speed
from discor_platform.__main__ import config_dir
from discor_platform.config.schema import register
from discor_platform.loop import first_non_finite
from discor_platform.weighting import learning_step


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--repeats", type=int, default=7)
    p.add_argument("--log-every", type=int, default=1000)
    a = p.parse_args()
    register()
    torch.set_num_threads(1)
    for algo in ("sac", "discor_sac"):
        with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
            cfg = compose("config", overrides=[f"algo={algo}", "env=halfcheetah", "algo.replay_size=100000"])
        agent, weighting, replay, rng = update_speed._lane(cfg, 0, "fp32", False)

        def step():  # update_speed.build's learning step
            idx = weighting.sample(replay, cfg.algo.batch_size, rng, 1000)
            batch = replay.get(idx, update_speed.DEVICE)
            learning_step(weighting, agent, idx, batch)

        for _ in range(3):
            step()
        steps = [update_speed.timed(step, 20) for _ in range(a.repeats)]
        checks = []
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            assert first_non_finite({"critic_loss": 1.0}, agent.state_dict()) is None
            checks.append(time.perf_counter() - t0)
        s, c = statistics.median(steps), statistics.median(checks)
        print(f"{algo}: learning step {1e3 * s:.2f} ms, check {1e3 * c:.2f} ms = {c / s:.2f} steps; "
              f"{100 * c / (a.log_every * s):.3f}% of a {a.log_every}-update window")


if __name__ == "__main__":
    main()
