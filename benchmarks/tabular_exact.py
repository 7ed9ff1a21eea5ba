"""Tabular exact mode: (1) the exact operators, sparse (as shipped) against a dense einsum
baseline in the same process, medians of repeats; (2) the projection (FQI's full-batch Adam
steps) of a whole run with subnormals flushed to zero (as shipped) against IEEE arithmetic, and
the direct fused-kernel Adam step (as shipped) against torch's Adam.step(), from the same
initial network, interleaved, and each against its fp32 matmul floor (the step's matmul FLOPs
at the measured rate of its largest product); with ``--floor-of RUNS``, the same floor for a
whole finished sweep (its runs' Adam steps from train.csv, 2 cores); (3) the wall time of one
exact-mode run per MDP and distribution through the real CLI (1 thread, as a 2-job local sweep
runs them), and the whole ``experiment=tabular_exact`` sweep extrapolated from them:
sum over (MDP, distribution) x (2 entropies x 4 seeds) / 2 cores.

    python benchmarks/tabular_exact.py [--mdps cliffwalk,grid16randomobs] [--iterations 300]
           [--distributions onpolicy,replay,uniform,per,discor,discor_oracle] [--repeats 5]
           [--skip-runs] [--floor-of results/tabular_exact/runs]
"""
from __future__ import annotations

import argparse
import copy
import csv
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from discor_platform.__main__ import config_dir
from discor_platform.agents import make_agent
from discor_platform.config.schema import register
from discor_platform.envs import make_env, spec_of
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


def _matmul_rate(rows: int, width: int, repeats: int) -> float:
    """FLOP/s of the step's largest product, [rows, width] x [width, width] in fp32."""
    a, b = torch.randn(rows, width), torch.randn(width, width)
    for _ in range(10):
        a @ b
    return 2 * rows * width * width / _median_time(lambda: [a @ b for _ in range(20)], repeats) * 20


def _step_flops(mdp, hidden) -> float:
    """Matmul FLOPs of one full-batch Adam step of the (h, h) MLP: the forward and weight
    gradients of all 3 layers, the input gradients of the top 2."""
    (S, A), d = (mdp.n_states, mdp.n_actions), mdp.features.shape[1]
    assert len(hidden) == 2 and hidden[0] == hidden[1], "two equal hidden layers"
    h = hidden[0]
    return 2 * S * (2 * d * h + 3 * h * h + 3 * h * A)


def sweep_floor(root: Path, repeats: int) -> None:
    """The fp32 matmul floor of a finished exact-mode sweep, from its runs' Adam steps."""
    from discor_platform.analysis.collect import log_file

    torch.set_num_threads(1)
    seconds, runs, rates = 0.0, 0, {}
    for run_json in sorted(root.rglob("run.json")):
        run = run_json.parent
        cfg = OmegaConf.load(run / ".hydra" / "config.yaml")
        if cfg.algo.name != "fqi" or cfg.algo.network != "mlp" or cfg.trainer.source != "exact":
            continue
        mdp = build_mdp(cfg.env.name)
        steps = pd.read_csv(log_file(run, "train.csv"))["fit_steps"].sum()  # plain or gzipped
        if mdp.n_states not in rates:
            rates[mdp.n_states] = _matmul_rate(mdp.n_states, cfg.algo.hidden_sizes[0], repeats)
        seconds += steps * _step_flops(mdp, list(cfg.algo.hidden_sizes)) / rates[mdp.n_states]
        runs += 1
    print(f"\nfp32 matmul floor of the {runs} exact-mode MLP runs under {root}: {seconds:.0f} core-seconds, "
          f"{seconds / 2 / 60:.1f} min on 2 cores")


def projection(names, repeats: int, iterations: int) -> None:
    """Subnormals appear late (a dead unit's first moment decays by 0.9 a step), so each repeat
    is a whole run's projections from the same initial network."""
    print(f"\nprojection of a {iterations}-iteration run (uniform weights, 1 thread, median of {repeats}):")
    torch.set_num_threads(1)
    register()
    for name in names:
        with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
            cfg = compose("config", overrides=[f"env={name}", "algo=fqi", "trainer=exact"])
        probe = make_env(cfg.env, 0, train=False)
        mdp = probe.unwrapped.mdp
        torch.manual_seed(0)
        agent = make_agent(cfg.algo, spec_of(cfg.env, probe), torch.device("cpu"), cfg.trainer, mdp,
                           cfg.precision, cfg.compile)
        w = torch.full((mdp.n_states * mdp.n_actions,), 1.0 / (mdp.n_states * mdp.n_actions))
        state = copy.deepcopy(agent.state_dict())
        # IEEE, flushed with torch's Adam.step() around the fused kernel, flushed with the direct
        # kernel call (as shipped: agents/flat.py)
        variants = {"ieee": (False, True), "wrapped": (True, False), "flushed": (True, True)}
        per_step = {v: [] for v in variants}
        for _ in range(repeats):
            for v, (ftz, direct) in variants.items():
                agent.load_state_dict(copy.deepcopy(state))
                agent.flush_subnormals, agent.opt._direct = ftz, direct
                t0, steps = time.perf_counter(), 0
                for _ in range(iterations):
                    steps += int(agent.fit(agent.targets(), w)[0]["fit_steps"])
                per_step[v].append((time.perf_counter() - t0) / steps)
        rate = _matmul_rate(mdp.n_states, cfg.algo.hidden_sizes[0], repeats)
        floor = _step_flops(mdp, list(cfg.algo.hidden_sizes)) / rate
        ieee, wrapped, flushed = (statistics.median(per_step[v]) for v in variants)
        print(f"  {name:20s} S={mdp.n_states:5d}  IEEE {ieee * 1e3:6.3f} ms/step, flushed {wrapped * 1e3:6.3f} "
              f"({ieee / wrapped:4.2f}x), + direct Adam {flushed * 1e3:6.3f} ({wrapped / flushed:4.2f}x); "
              f"matmul floor {floor * 1e3:6.3f} ms: shipped is {flushed / floor:4.1f}x it", flush=True)
        probe.close()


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
    ap.add_argument("--floor-of", type=Path, help="a finished sweep's runs: its fp32 matmul floor only")
    args = ap.parse_args()
    if args.floor_of:
        return sweep_floor(args.floor_of, args.repeats)
    names = args.mdps.split(",")
    operators(names, args.repeats)
    projection(names, args.repeats, args.iterations)
    if not args.skip_runs:
        runs(names, args.distributions.split(","), args.iterations)


if __name__ == "__main__":
    main()
