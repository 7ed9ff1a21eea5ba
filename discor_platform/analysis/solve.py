"""Iterations until a run is solved, against a swept configuration value (Theorem 2.1: the
tree MDP's depth). A run is solved at the first evaluation from which the metric stays on
the good side of the threshold until its last evaluation; never: it counts as unsolved.

    python -m discor_platform.analysis.solve results/tabular_tree/runs --by env.depth \\
        --criterion value_error<=0.01 --criterion normalized_return>=0.9 --out results/tabular_tree
"""
from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path
from typing import List, Optional

import numpy as np
import pandas as pd

from discor_platform.analysis.aggregate import bootstrap_ci
from discor_platform.analysis.collect import collect, tidy_eval

_CRITERION = re.compile(r"^(?P<metric>\w+)(?P<op><=|>=)(?P<eps>[-+0-9.eE]+)$")


def solved_at(steps: np.ndarray, values: np.ndarray, op: str, eps: float) -> float:
    """The first step from which every later value meets ``op eps`` (inf: never)."""
    good = values <= eps if op == "<=" else values >= eps
    if not good[-1]:
        return float("inf")
    bad = np.flatnonzero(~good)
    return float(steps[bad[-1] + 1] if len(bad) else steps[0])


def solve_table(paths: List[Path], by: str, criterion: str) -> pd.DataFrame:
    m = _CRITERION.match(criterion.replace(" ", ""))
    if m is None:
        raise ValueError(f"criterion {criterion!r}: write <metric><=<eps> or <metric>>=<eps>")
    metric, op, eps = m.group("metric"), m.group("op"), float(m.group("eps"))
    runs, _ = collect(paths)
    table = tidy_eval(runs)
    if metric not in table:
        raise ValueError(f"no eval.csv column {metric!r}; columns: {', '.join(map(str, table.columns))}")
    value_of = {str(r.path): r.config.get(by) for r in runs}
    # DisCor's earlier tabular temperature rule is another distribution, never pooled with the paper's
    rule_of = {str(r.path): r.config.get("algo.weighting.tau_rule") for r in runs}
    rows = []
    for (run_dir, weighting, seed), g in table.groupby(["run_dir", "weighting", "seed"]):
        g = g.sort_values("step")
        if rule_of[run_dir] == "mean_exponent":
            weighting = f"{weighting} (tau_rule=mean_exponent)"
        rows.append({by: value_of[run_dir], "weighting": weighting, "seed": seed,
                     "solved_at": solved_at(g["step"].to_numpy(), pd.to_numeric(g[metric]).to_numpy(), op, eps),
                     "budget": int(g["step"].max())})
    per_run = pd.DataFrame(rows)
    out = []
    for (value, weighting), g in per_run.groupby([by, "weighting"]):
        it = g["solved_at"].to_numpy()
        capped = np.minimum(it, g["budget"].to_numpy() + 1)  # unsolved: beyond the budget
        lo, hi = bootstrap_ci(capped, stat=np.median)
        out.append({by: value, "weighting": weighting, "criterion": criterion, "n_seeds": len(it),
                    "solved": int(np.isfinite(it).sum()), "median_iterations": float(np.median(capped)),
                    "ci_low": lo, "ci_high": hi, "budget": int(g["budget"].max()),
                    "per_seed": " ".join("never" if not np.isfinite(x) else str(int(x)) for x in it)})
    return pd.DataFrame(out).sort_values([by, "weighting"])


def figure(solve: pd.DataFrame, by: str, out: Path, name: str) -> str:
    from discor_platform.analysis.figures import _save
    from discor_platform.analysis.style import colours
    import matplotlib.pyplot as plt

    colour = colours(solve["weighting"])
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    for w, g in solve.groupby("weighting"):
        med = g["median_iterations"].to_numpy()
        ax.errorbar(g[by].to_numpy(), med, yerr=np.stack([med - g["ci_low"].to_numpy(), g["ci_high"].to_numpy() - med]),
                    color=colour[w], marker="o", capsize=3, label=f"{w} (n={int(g['n_seeds'].max())})")
    budget = int(solve["budget"].max())
    ax.axhline(budget + 1, color="grey", ls=":", lw=1, label=f"not solved in {budget}")
    ax.set(yscale="log", xlabel=by.split(".")[-1], ylabel="FQI iterations to solve",
           title=f"{solve['criterion'].iloc[0]}: median and 95% CI over seeds")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, out / "figures", name)[0]


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python -m discor_platform.analysis.solve", description=__doc__.split("\n\n")[0])
    p.add_argument("paths", nargs="+", type=Path)
    p.add_argument("--by", required=True, help="the swept configuration key, e.g. env.depth")
    p.add_argument("--criterion", action="append", required=True, help="e.g. value_error<=0.01 (repeatable)")
    p.add_argument("--out", type=Path, required=True)
    a = p.parse_args(argv)
    lines = []
    try:
        for i, criterion in enumerate(a.criterion):
            solve = solve_table(a.paths, a.by, criterion)
            a.out.mkdir(parents=True, exist_ok=True)
            solve.to_csv(a.out / f"solve_{i}.csv", index=False)
            figure(solve, a.by, a.out, f"solve_{i}")
            lines += [f"### {criterion}", "",
                      f"| {a.by} | weighting | solved / n | median iterations [95% CI] | per seed |",
                      "|---|---|---|---|---|"]
            lines += [f"| {r[a.by]} | {r['weighting']} | {r['solved']}/{r['n_seeds']} | {r['median_iterations']:.0f} "
                      f"[{r['ci_low']:.0f}, {r['ci_high']:.0f}] | {r['per_seed']} |" for _, r in solve.iterrows()]
            lines.append("")
    except ValueError as err:
        print(f"discor_platform.analysis.solve: error: {err}", file=sys.stderr)
        return 2
    (a.out / "solve.md").write_text("\n".join(lines))
    print(f"discor_platform.analysis.solve: wrote {a.out / 'solve.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
