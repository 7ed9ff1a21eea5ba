"""Tabular exact mode: (1) the exact operators, sparse (as shipped) against a dense einsum
baseline in the same process, medians of repeats; (2) the wall time of one exact-mode run
per MDP and distribution through the real CLI (1 thread, as a 2-job local sweep runs
them), and the whole ``experiment=tabular_exact`` sweep extrapolated from them:
sum over (MDP, distribution) x (2 entropies x 4 seeds) / 2 cores.

    python benchmarks/tabular_exact.py [--mdps cliffwalk,grid16randomobs] [--iterations 300]
           [--distributions onpolicy,replay,uniform,per,discor,discor_oracle] [--repeats 5]
"""
from __future__ import annotations

import argparse
import csv
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from discor_platform.tabular import MDP_NAMES, build_mdp
from discor_platform.tabular.mdp import backup, boltzmann, visitation

DISTRIBUTIONS = ("onpolicy", "replay", "uniform", "per", "discor", "discor_oracle")


def _median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def operators(names, repeats: int) -> None:
    print("exact operators per call (median), sparse vs dense einsum baseline:")
    for name in names:
        mdp = build_mdp(name)
        P = mdp.dense_P()
        Q = np.random.default_rng(0).normal(size=(mdp.n_states, mdp.n_actions))
        pi = boltzmann(Q, 0.1)

        def dense_backup():
            v = 0.1 * np.log(np.exp(Q / 0.1).sum(1))
            return mdp.R + 0.95 * np.einsum("sap,p->sa", P, v)

        def dense_visitation():
            d, total = mdp.rho0.copy(), np.zeros(mdp.n_states)
            for _ in range(mdp.horizon):
                total += d
                d = np.einsum("s,sa,sap->p", d, pi, P)
            return total[:, None] / mdp.horizon * pi

        sb, db = _median_time(lambda: backup(mdp, Q, 0.95, 0.1), repeats), _median_time(dense_backup, repeats)
        sv, dv = _median_time(lambda: visitation(mdp, pi), repeats), _median_time(dense_visitation, repeats)
        print(f"  {name:20s} S={mdp.n_states:5d}  backup {sb * 1e3:7.3f} ms ({db / sb:6.1f}x faster than dense)"
              f"   d^pi {sv * 1e3:7.3f} ms ({dv / sv:6.1f}x)")


def runs(names, distributions, iterations: int) -> None:
    print(f"\none exact-mode run ({iterations} iterations, entropy 0.01, seed 0, 1 thread) through the CLI:")
    total = 0.0
    for name in names:
        for dist in distributions:
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                subprocess.run([sys.executable, "-m", "discor_platform", f"env={name}", "algo=fqi", "trainer=exact",
                                f"algo/weighting={dist}", f"trainer.total_steps={iterations}", "threads=1",
                                "trainer.progress_bar=false"], cwd=tmp, check=True, capture_output=True)
                wall = time.perf_counter() - t0
                (train,) = Path(tmp).rglob("train.csv")
                with open(train) as f:
                    steps = sum(float(r["fit_steps"]) for r in csv.DictReader(f))
            total += wall
            print(f"  {name:20s} {dist:14s} {wall:8.1f} s   {steps:8.0f} Adam steps   "
                  f"{wall / max(steps, 1) * 1e3:5.2f} ms/step", flush=True)
    print(f"\nsum {total:.0f} s; the full sweep (x 2 entropies x 4 seeds, 2 jobs in parallel) "
          f"~ {total * 8 / 2 / 3600:.2f} h for these MDPs and distributions")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--mdps", default=",".join(n for n in MDP_NAMES if n != "tree"))
    ap.add_argument("--distributions", default=",".join(DISTRIBUTIONS))
    ap.add_argument("--iterations", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--skip-runs", action="store_true")
    args = ap.parse_args()
    names = args.mdps.split(",")
    operators(names, args.repeats)
    if not args.skip_runs:
        runs(names, args.distributions.split(","), args.iterations)


if __name__ == "__main__":
    main()
