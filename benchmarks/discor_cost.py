"""What DisCor adds to a SAC learning step (HalfCheetah-v5 sizes: obs 17, act 6, 256x256, batch
256), as the time of one DisCor-SAC update over one SAC update timed in the same process,
interleaved, medians of N repeats:

  next_actions=independent  two fresh policy samples a'', a''' (a 2B-row actor and Delta_bar pass)
  next_actions=shared       the critic target's own a' (no extra actor pass, a B-row Delta_bar pass)

Beside the times it prints each update's matmul FLOPs as torch's FlopCounterMode counts them
(forward and backward) and their ratio to SAC's: the floor a DisCor update reaches when every
update is bound by its matmuls. The error models (the critics' shape plus one hidden layer) run
forward at s' and forward + backward at s.

    python benchmarks/discor_cost.py [--repeats 5] [--updates 200] [--threads 2] [--precision fp32]
"""
from __future__ import annotations

import argparse
import json
import statistics

import torch
from torch.utils.flop_counter import FlopCounterMode

from discor_platform.config.schema import register
from discor_platform.lane import set_determinism
from update_speed import build, timed

VARIANTS = {"sac": ("sac", []), "discor_independent": ("discor_sac", ["algo.weighting.next_actions=independent"]),
            "discor_shared": ("discor_sac", ["algo.weighting.next_actions=shared"])}


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--updates", type=int, default=200)
    p.add_argument("--threads", type=int, default=0)
    p.add_argument("--precision", default="fp32")
    a = p.parse_args()
    register()
    set_determinism(True)
    if a.threads:
        torch.set_num_threads(a.threads)
    steps = {}
    for name, (algo, overrides) in VARIANTS.items():
        step, _ = build(algo, a.precision, False, 1, overrides=overrides)
        for _ in range(20):
            step()
        steps[name] = step
    flops = {}
    for name, step in steps.items():
        with FlopCounterMode(display=False) as counter:
            step()
        flops[name] = counter.get_total_flops()
    times = {name: [] for name in steps}
    for _ in range(a.repeats):
        for name, step in steps.items():
            times[name].append(timed(step, a.updates))
    med = {name: statistics.median(t) for name, t in times.items()}
    out = {name: {"ms_per_update": round(1e3 * m, 3), "x_sac": round(m / med["sac"], 3),
                  "mflop_per_update": round(flops[name] / 1e6, 1), "flops_x_sac": round(flops[name] / flops["sac"], 3),
                  "all_ms": [round(1e3 * t, 3) for t in times[name]]} for name, m in med.items()}
    print(json.dumps({"threads": torch.get_num_threads(), "precision": a.precision, **out}, indent=1))


if __name__ == "__main__":
    main()
