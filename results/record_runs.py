"""The record's runs chosen by their configuration values (their .hydra/config.yaml), not by
report labels, and their per-seed statistics: what verdicts.py, replication_table.py and
paper_figures.py read."""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Dict, List

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from discor_platform.analysis.collect import collect  # noqa: E402
from discor_platform.config.history import ADDED_LATER, ran_as  # noqa: E402

HERE = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent
K0 = 150  # row 7: Theorem 3.2 holds for k >= k0; the second half of the 300 iterations
BUDGET_SHARE = 0.25  # below this share of the paper's budget a row is not tested as stated

MDPS = ["grid16randomobs", "grid16onehot", "grid16smoothobs", "grid16smoothsparse", "grid16randomsparse",
        "cliffwalk", "sparsegraph", "mountaincar"]
FQI = {"algo.legacy_rtol_latch": True, "algo.network": "mlp"}
# DisCor as the paper states it: Delta_0 = 0, tau by App. H.2's moving average, eta 0.005
DISCOR = {**FQI, "algo.weighting.name": "discor", "algo.weighting.tau_rule": "moving_average",
          "algo.weighting.delta_init": "zero", "algo.weighting.exact_base": "uniform",
          "algo.weighting.tau_rate": 0.005, "algo.weighting.fixed_tau": False}
ORACLE = {**FQI, "algo.weighting.name": "discor_oracle", "algo.weighting.tau_rule": "moving_average",
          "algo.weighting.tau_rate": 0.005, "algo.weighting.fixed_tau": False}


def w(name: str, **extra) -> dict:
    return {**FQI, "algo.weighting.name": name, **extra}


_RUNS: Dict[str, list] = {}


def runs_of(exp: str) -> list:
    if exp not in _RUNS:
        _RUNS[exp] = [r for r in collect([HERE / exp / "runs"])[0] if r.status == "finished"]
    return _RUNS[exp]


def _matches(run, selector: dict) -> bool:
    """Every selected key has its value; a key added to the config after the run was made counts
    with the value the run ran as (config/history.py's ADDED_LATER)."""
    def value_of(key):
        if key in run.config:
            return run.config[key]
        return ran_as(key, run.config) if key in ADDED_LATER else KeyError
    return all(value_of(key) == value for key, value in selector.items())


def statistic(run, metric: str, stat: str) -> float:
    ev = run.eval[run.eval[metric].notna()].sort_values("step") if metric in run.eval else None
    if ev is None or ev.empty:
        return np.nan
    values = ev[metric].to_numpy(float)
    if stat == "final":
        return float(values[-1])
    if stat == "mean":
        return float(values.mean())
    if stat == "late":  # k >= K0
        return float(values[ev["step"].to_numpy() >= K0].mean())
    raise ValueError(stat)


def per_seed(exp: str, selector: dict, metric: str, stat: str, envs: List[str]) -> np.ndarray:
    """Each seed's mean over ``envs`` of the statistic (seeds missing an env are left out)."""
    by_seed: Dict[int, Dict[str, float]] = {}
    for r in runs_of(exp):
        env = r.label["env"]
        if env in envs and _matches(r, selector):
            seed = int(r.label["seed"])
            if env in by_seed.setdefault(seed, {}):
                raise ValueError(f"{exp}: two runs of seed {seed} on {env} match {selector}")
            by_seed[seed][env] = statistic(r, metric, stat)
    return np.array([np.mean([v[e] for e in envs]) for s, v in sorted(by_seed.items()) if set(v) == set(envs)])
