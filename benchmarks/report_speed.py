"""Time the report on many synthetic runs (default 1,000 runs x 100 evaluations):
collection, aggregation, figures and dashboard. Target: under a minute on 2 cores.

    python benchmarks/report_speed.py [--runs 1000] [--evals 100] [--repeats 3]
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from discor_platform.analysis.report import report


def make_runs(root: Path, n_runs: int, n_evals: int) -> None:
    rng = np.random.default_rng(0)
    envs, algos = [f"env{i}" for i in range(10)], ["sac", "per_sac", "discor_sac", "dqn", "discor_dqn"]
    steps = np.arange(n_evals) * 1000
    for i in range(n_runs):
        env, algo, seed = envs[i % 10], algos[(i // 10) % 5], i // 50
        d = root / env / algo / f"seed{seed}"
        (d / ".hydra").mkdir(parents=True)
        cfg = {"seed": seed, "experiment": "bench", "algo": {"name": algo, "weighting": {"name": "uniform"}},
               "env": {"name": env, "suite": "synthetic"}, "trainer": {"total_steps": int(steps[-1])}}
        (d / ".hydra" / "config.yaml").write_text(yaml.safe_dump(cfg))
        (d / "run.json").write_text(json.dumps({"status": "finished", "env": env, "algo": algo, "seed": seed}))
        ret = np.cumsum(rng.normal(1.0, 1.0, n_evals))
        pd.DataFrame({"step": steps, "task": env, "episodes": 10, "return_mean": ret, "return_std": 1.0,
                      "success_rate": ""}).to_csv(d / "eval.csv", index=False)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--runs", type=int, default=1000)
    p.add_argument("--evals", type=int, default=100)
    p.add_argument("--repeats", type=int, default=3)
    a = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        make_runs(root / "runs", a.runs, a.evals)
        times = []
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            report([root / "runs"], root / "out", quiet=True)
            times.append(time.perf_counter() - t0)
    print(json.dumps({"runs": a.runs, "evals": a.evals, "seconds_median": round(statistics.median(times), 2),
                      "seconds": [round(t, 2) for t in times]}))
    sys.exit(0)


if __name__ == "__main__":
    main()
