"""Statistics over seeds (the unit of replication; evaluation episodes are already
averaged inside a run): means with percentile-bootstrap CIs, IQM, and rliable's
stratified-bootstrap aggregates across tasks."""
from __future__ import annotations

import contextlib
from typing import Dict, Optional

import numpy as np
import pandas as pd

CI = 0.95
BOOTSTRAP_REPS = 2000
BOOTSTRAP_SEED = 0


def bootstrap_ci(values: np.ndarray, reps: int = BOOTSTRAP_REPS, seed: int = BOOTSTRAP_SEED, stat=np.mean):
    """Percentile bootstrap CI of ``stat`` over seeds; a single seed gives a zero-width interval."""
    values = np.asarray(values, float)
    if len(values) < 2:
        return float(values.mean()), float(values.mean())
    rng = np.random.default_rng(seed)
    resamples = values[rng.integers(0, len(values), size=(reps, len(values)))]
    stats = stat(resamples, axis=1)
    lo, hi = np.quantile(stats, [(1 - CI) / 2, 1 - (1 - CI) / 2])
    return float(lo), float(hi)


def iqm(values: np.ndarray, axis=None) -> np.ndarray:
    """Interquartile mean: the mean of the middle 50% (scipy's 25%-trimmed mean, as rliable)."""
    from scipy.stats import trim_mean

    return trim_mean(np.asarray(values, float), 0.25, axis=axis)


def metric_of(table: pd.DataFrame) -> str:
    """Success rate where every row defines it (MetaWorld), otherwise return."""
    rate = pd.to_numeric(table["success_rate"], errors="coerce")
    return "success_rate" if len(table) and rate.notna().all() else "return_mean"


def per_run_curve(table: pd.DataFrame, metric: str) -> pd.DataFrame:
    """One value per (run, step): the mean over a multi-task run's tasks."""
    t = table.assign(value=pd.to_numeric(table[metric], errors="coerce"))
    keys = ["env", "config", "config_id", "seed", "step"]
    return t.groupby(keys, as_index=False)["value"].mean()


def learning_curves(table: pd.DataFrame, metric: str) -> pd.DataFrame:
    """Mean and bootstrap CI over seeds at every (env, configuration, step). Groups of the
    same seed count share bootstrap_ci's resample indices (one fixed seed), so they are
    resampled together: a 10^6-row eval.csv takes seconds, not minutes, with the same numbers."""
    runs = per_run_curve(table, metric)
    if runs.empty:
        return pd.DataFrame(columns=["env", "config", "step", "mean", "ci_low", "ci_high", "n_seeds"])
    keys = ["env", "config_id", "config", "step"]
    runs = runs.sort_values(keys, kind="stable")  # groupby's order; seeds keep theirs inside a group
    code = runs.groupby(keys, sort=False).ngroup().to_numpy()
    starts = np.flatnonzero(np.r_[True, code[1:] != code[:-1]])
    sizes = np.diff(np.r_[starts, len(code)])
    values = runs["value"].to_numpy(float)
    mean, lo, hi = np.empty(len(starts)), np.empty(len(starts)), np.empty(len(starts))
    for n in np.unique(sizes):
        which = np.flatnonzero(sizes == n)
        block = values[starts[which][:, None] + np.arange(n)]            # [groups, n seeds]
        clean = ~np.isnan(block).any(axis=1)
        mean[which[clean]] = block[clean].mean(axis=1)
        lo[which[clean]], hi[which[clean]] = _bootstrap_rows(block[clean])
        for g in which[~clean]:  # a seed without a value: the mean skips it, the interval is NaN
            row = block[g == which][0]
            mean[g] = pd.Series(row).mean()
            lo[g], hi[g] = bootstrap_ci(row)
    first = runs.iloc[starts]
    return pd.DataFrame({"env": first["env"].to_numpy(), "config": first["config"].to_numpy(),
                         "step": first["step"].to_numpy(), "mean": mean, "ci_low": lo, "ci_high": hi,
                         "n_seeds": sizes})


def _bootstrap_rows(block: np.ndarray):
    """bootstrap_ci of every row of ``block`` (rows of one length), in chunks of ~2^24 numbers."""
    n = block.shape[1]
    if len(block) == 0 or n < 2:
        return block[:, 0].copy() if n else np.empty(0), block[:, 0].copy() if n else np.empty(0)
    idx = np.random.default_rng(BOOTSTRAP_SEED).integers(0, n, size=(BOOTSTRAP_REPS, n))
    lo, hi = np.empty(len(block)), np.empty(len(block))
    chunk = max(1, 2 ** 24 // (BOOTSTRAP_REPS * n))
    for i in range(0, len(block), chunk):
        rows = block[i:i + chunk]
        # means over 2-D [*, n] rows, as bootstrap_ci takes them: numpy sums a 3-D array's last
        # axis in another order for n >= 8 (1-ulp differences)
        stats = rows[:, idx].reshape(-1, n).mean(axis=1).reshape(len(rows), BOOTSTRAP_REPS)
        lo[i:i + chunk], hi[i:i + chunk] = np.quantile(stats, [(1 - CI) / 2, 1 - (1 - CI) / 2], axis=1)
    return lo, hi


def final_scores(table: pd.DataFrame, metric: str) -> pd.DataFrame:
    """Each run's value at its last evaluation (partial runs: their last row, marked)."""
    runs = per_run_curve(table, metric)
    last = runs.sort_values("step").groupby(["env", "config", "config_id", "seed"], as_index=False).last()
    status = table.groupby(["config_id", "seed"])["status"].first().rename("status").reset_index()
    return last.merge(status, on=["config_id", "seed"], how="left")


def summary(final: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for (env, _, config), g in final.groupby(["env", "config_id", "config"]):
        v = g["value"].to_numpy()
        lo, hi = bootstrap_ci(v)
        rows.append({"env": env, "config": config, "n_seeds": len(v), "mean": v.mean(), "ci_low": lo, "ci_high": hi,
                     "iqm": float(iqm(v)), "final_step_min": int(g["step"].min()),
                     "partial_runs": int((g["status"] != "finished").sum())})
    return pd.DataFrame(rows)


def final_per_task(table: pd.DataFrame, metric: str) -> pd.DataFrame:
    """Each run's last value on each of its tasks."""
    t = table.assign(value=pd.to_numeric(table[metric], errors="coerce"))
    return t.sort_values("step").groupby(["env", "config_id", "config", "seed", "task"], as_index=False).last()


def nontrivial_tasks(table: pd.DataFrame, metric: str, threshold: float) -> pd.DataFrame:
    """Multi-task environments: per configuration, how many tasks have a mean final value
    (over seeds) above ``threshold`` (the paper's "non-trivial return on 7/10 tasks")."""
    last = final_per_task(table, metric)
    per_task = last.groupby(["env", "config_id", "config", "task"], as_index=False)["value"].mean()
    multi = per_task.groupby("env")["task"].transform("nunique") > 1
    counts = per_task[multi].assign(nontrivial=lambda d: d["value"] > threshold)
    return counts.groupby(["env", "config"], as_index=False).agg(tasks=("task", "nunique"),
                                                                   tasks_nontrivial=("nontrivial", "sum"))


def _md(text) -> str:
    """A Markdown table cell that renders as the text it holds: no HTML, no column breaks."""
    return (str(text).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace("|", "\\|")
            .replace("\n", " "))


def summary_markdown(s: pd.DataFrame, metric: str) -> str:
    lines = [f"| env | configuration | n | final {metric} (mean [95% CI]) | IQM |", "|---|---|---|---|---|"]
    for r in s.itertuples():
        partial = f" ({r.partial_runs} partial)" if r.partial_runs else ""
        interval = f"[{r.ci_low:.3g}, {r.ci_high:.3g}]" if r.n_seeds > 1 else "(n = 1, no interval)"
        lines.append(f"| {_md(r.env)} | {_md(r.config)} | {r.n_seeds}{partial} | {r.mean:.3g} {interval} "
                     f"| {r.iqm:.3g} |")
    return "\n".join(lines) + "\n"


def score_matrices(final: pd.DataFrame) -> Optional[Dict[str, np.ndarray]]:
    """rliable's input: per algorithm a [runs x tasks] matrix of normalised final scores.
    Scores are min-max normalised per task over every run of that task (returns of
    different tasks are not comparable otherwise); runs are truncated to the smallest
    seed count so every matrix is rectangular. None if fewer than two tasks or algorithms."""
    envs, configs = sorted(final["env"].unique()), sorted(final["config"].unique())
    if len(configs) < 2:
        return None
    out = {}
    for config in configs:
        cols = []
        for env in envs:
            g = final[(final["config"] == config) & (final["env"] == env)]
            if g.empty:
                return None
            all_env = final[final["env"] == env]["value"]
            span = all_env.max() - all_env.min()
            cols.append(((g.sort_values("seed")["value"] - all_env.min()) / (span if span > 0 else 1.0)).to_numpy())
        n = min(len(c) for c in cols)
        out[config] = np.stack([c[:n] for c in cols], axis=1)
    n = min(m.shape[0] for m in out.values())
    return {k: v[:n] for k, v in out.items()} if n >= 1 else None


MAX_POI_PAIRS = 12  # more pairs than this make an unreadable figure (and a slow bootstrap)


def rliable_aggregates(matrices: Dict[str, np.ndarray], reps: int = 1000, poi_reps: int = 200):
    """IQM and mean with stratified bootstrap CIs, and the probability of improvement of
    each DisCor configuration over every other one (its bootstrap is quadratic in the
    seeds, hence fewer repetitions: the CI's ends move by about 0.01)."""
    from rliable import library as rly
    from rliable import metrics

    fn = lambda x: np.array([metrics.aggregate_iqm(x), metrics.aggregate_mean(x)])  # noqa: E731
    with seeded_global_rng(), quiet_rliable():
        point, interval = rly.get_interval_estimates(matrices, fn, reps=reps)
    with seeded_global_rng(), quiet_rliable():
        poi = _probability_of_improvement(matrices, poi_reps)
    return point, interval, poi


@contextlib.contextmanager
def quiet_rliable():
    """rliable logs 'Calculating estimates for <key> ...' per configuration through absl, which
    a sweep's Hydra logging prints as [HYDRA] lines: the report says what it does itself."""
    from absl import logging as absl_logging

    # absl's own verbosity: setting its Python logger's level alone is undone by absl on its
    # first log call (it sets that level from the verbosity flag), which let the first call print.
    verbosity = absl_logging.get_verbosity()
    absl_logging.set_verbosity(absl_logging.WARNING)
    try:
        yield
    finally:
        absl_logging.set_verbosity(verbosity)


@contextlib.contextmanager
def seeded_global_rng(seed: int = BOOTSTRAP_SEED):
    """rliable draws its bootstrap indices from numpy's global RNG (its random_state reaches only
    arch, which deprecates it and draws nothing with it): seed it for one estimate and restore it
    after, so a figure is the same every time."""
    saved = np.random.get_state()
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(saved)


def _probability_of_improvement(matrices, poi_reps: int):
    from rliable import library as rly
    from rliable import metrics

    pairs = {}
    for a in (k for k in matrices if "discor" in k and "oracle" not in k):
        for b in matrices:
            if b != a:
                pairs[f"{a},{b}"] = (matrices[a], matrices[b])
    if not pairs or len(pairs) > MAX_POI_PAIRS:
        return None
    return rly.get_interval_estimates(pairs, metrics.probability_of_improvement, reps=poi_reps)
