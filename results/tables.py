"""The numbers of results/README.md, computed from the committed reports' tidy tables (never
typed by hand): `python results/tables.py > results/tables.md` (or `python results/tables.py <folder>`).

Per experiment: final values per environment and configuration (mean over seeds, 95%
percentile-bootstrap CI over seeds, n), and for the tabular suite the mean over the MDPs
(each seed's mean over MDPs, then mean and CI over seeds)."""
from __future__ import annotations

import re
import sys
from pathlib import Path
from typing import List

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from discor_platform.analysis.aggregate import bootstrap_ci  # noqa: E402
from discor_platform.analysis.style import short_labels  # noqa: E402
from discor_platform.analysis.tidy_file import read_evaluations  # noqa: E402

HERE = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent  # the record's folder


# keys that name a tabular configuration, with the value a label leaves out (the default)
LABEL_KEYS = (("weighting", "delta_init", "zero"), ("weighting", "exact_base", "uniform"),
              ("weighting", "tau_rule", "moving_average"), ("weighting", "tau_rate", 0.005),
              ("weighting", "fixed_tau", False), ("weighting", "tau_init", 10.0),
              ("algo", "network", "mlp"), ("algo", "legacy_rtol_latch", True))


def readable_label(exp: str, run_dir: str) -> str:
    """'discor, tau_rule=mean_exponent, alpha=0.01': the distribution, the keys that differ from
    their defaults (tau_init only where tau is fixed) and the entropy weight, read from the run's
    .hydra/config.yaml."""
    import yaml

    cfg = yaml.safe_load((HERE / exp / run_dir / ".hydra" / "config.yaml").read_text())
    algo = cfg.get("algo", {})
    weighting = algo.get("weighting", {})
    parts = [str(weighting.get("name", algo.get("name")))]
    for where, key, default in LABEL_KEYS:
        node = weighting if where == "weighting" else algo
        if key in node and node[key] != default and (key != "tau_init" or weighting.get("fixed_tau")):
            parts.append(f"{key}={node[key]}")
    if "alpha" in algo:
        parts.append(f"alpha={algo['alpha']}")
    return ", ".join(parts)


def finals(exp: str, metric: str, reduce: str = "last", part: str | None = None) -> pd.DataFrame:
    """Each run's value of ``metric`` at its last evaluation (or its mean over evaluations);
    with ``part`` (e.g. "alpha=0.1"), only the configurations whose label has it, labelled
    without it. Tabular experiments are labelled from their configs (readable_label)."""
    t = read_evaluations(HERE / exp)
    t = t[t[metric].notna()].sort_values("step")
    grouped = t.groupby(["env", "config", "seed"], as_index=False)
    last = grouped.last() if reduce == "last" else grouped.agg({metric: "mean"})
    if exp.startswith("tabular") or exp == "replication":
        run_dirs = t.groupby("config")["run_dir"].first()
        labels = {c: readable_label(exp, run_dirs[c]) for c in t["config"].unique()}
    else:
        labels = short_labels(t["config"].unique())
    last = last.assign(label=last["config"].map(labels))
    if part is None:
        return last
    pattern = rf"(?:^|, ){re.escape(part)}(?=,|$)"
    last = last[last["label"].str.contains(pattern)]
    return last.assign(label=last["label"].str.replace(pattern, "", regex=True).str.lstrip(", "))


def cell(values) -> str:
    v = np.asarray(values, float)
    lo, hi = bootstrap_ci(v)
    return f"{v.mean():.2f} [{lo:.2f}, {hi:.2f}]"


def per_env_table(exp: str, metric: str, order=None, mean_over_envs: bool = True, reduce: str = "last",
                  part: str | None = None) -> str:
    f = finals(exp, metric, reduce, part)
    labels = order or sorted(f["label"].unique())
    labels = [lab for lab in labels if lab in set(f["label"])]
    n = f.groupby("label")["seed"].nunique()
    if f["env"].nunique() == 1:  # one environment: one row per configuration
        lines = [f"| configuration ({f['env'].iloc[0]}) | n | {metric} |", "|---|---|---|"]
        return "\n".join(lines + [f"| {lab} | {n[lab]} | {cell(f[f['label'] == lab][metric])} |" for lab in labels])
    lines = ["| env | " + " | ".join(f"{lab} (n={n[lab]})" for lab in labels) + " |",
             "|---|" + "---|" * len(labels)]
    for env, g in f.groupby("env"):
        lines.append(f"| {env} | " + " | ".join(cell(g[g["label"] == lab][metric]) if (g["label"] == lab).any() else ""
                                               for lab in labels) + " |")
    if mean_over_envs and f["env"].nunique() > 1:
        per_seed = f.groupby(["label", "seed"])[metric].mean()
        envs = f.groupby("label")["env"].nunique()
        lines.append("| **mean over envs** | " + " | ".join(
            f"**{cell(per_seed[lab])}**" + ("" if envs[lab] == f["env"].nunique() else f" ({envs[lab]} envs)")
            for lab in labels) + " |")
    return "\n".join(lines)


def provenance() -> List[str]:
    """Per experiment: its runs by commit (a dirty tree flagged) and by the CPU that made them."""
    import json
    from collections import Counter

    lines = ["## Provenance: the commit and the CPU of every run", "",
             "| experiment | runs | commits (runs) | from a dirty tree | CPU (runs) |", "|---|---|---|---|---|"]
    for exp in sorted(p.name for p in HERE.iterdir() if (p / "runs").is_dir()):
        infos = [json.loads(f.read_text()) for f in sorted((HERE / exp / "runs").rglob("run.json"))]
        commits = Counter((i.get("git") or {}).get("commit", "?")[:7] for i in infos)
        dirty = sum(bool((i.get("git") or {}).get("dirty")) for i in infos)
        cpus = Counter(f"{i['cpu']['model']} ({i['cpu']['torch_cpu_capability']})" if i.get("cpu") else "not recorded"
                       for i in infos)
        lines.append(f"| {exp} | {len(infos)} | " + ", ".join(f"{c} ({n})" for c, n in sorted(commits.items()))
                     + f" | {dirty} | " + ", ".join(f"{c}: {n}" for c, n in sorted(cpus.items())) + " |")
    return lines + [""]


def main() -> None:
    out = ["# Tables of the results record", "", "Generated by `python results/tables.py` from the reports' "
           "`evaluations/`; mean [95% bootstrap CI] over seeds, n seeds per configuration.", ""]
    order = ["onpolicy", "replay", "uniform", "per", "discor", "discor, tau_rate=0.05", "discor, tau_rate=0.5",
             "discor, delta_init=reward_bound", "discor, exact_base=replay", "discor_oracle",
             "discor, tau_rule=mean_exponent", "discor, delta_init=reward_bound, tau_rule=mean_exponent",
             "discor, exact_base=replay, tau_rule=mean_exponent", "discor_oracle, tau_rule=mean_exponent"]
    if (HERE / "tabular_exact" / "evaluations").is_dir():
        for metric, reduce, what in (
                ("normalized_return_smoothed", "last", "final smoothed normalised return (Fig. 5)"),
                ("value_error", "last", "final value error E_k (Fig. 4, 11, 12)"),
                ("value_error", "mean", "value error E_k, mean over the 300 iterations"),
                ("corr_visitation_bellman_error", "mean", "corr(d^pi_k, Bellman error after the update), mean over "
                                                          "iterations (Section 3)"),
                ("corr_visitation_value_error_change", "mean", "corr(d^pi_k, change in |Q - Q*|), mean over "
                                                               "iterations"),
                ("delta_covers_frac", "mean", "fraction (under d^pi_k) with Delta_k >= |Q_k - Q*|, mean over "
                                              "iterations"),
                ("delta_spearman", "mean", "Spearman(Delta_k, |Q_k - Q*|), mean over iterations"),
                ("weights_tv_oracle", "mean", "TV(DisCor's weights, the oracle's), mean over iterations")):
            for entropy in ("0.01", "0.1"):
                out += [f"## tabular_exact, entropy {entropy}: {what}", "",
                        per_env_table("tabular_exact", metric, order, reduce=reduce, part=f"alpha={entropy}"), ""]
    if (HERE / "tabular_discor_variants" / "evaluations").is_dir():
        for metric, reduce, what in (
                ("normalized_return_smoothed", "last", "final smoothed normalised return"),
                ("value_error", "last", "final value error E_k"),
                ("delta_covers_frac", "mean", "fraction (under d^pi_k) with Delta_k >= |Q_k - Q*|, mean over "
                                              "iterations"),
                ("delta_spearman", "mean", "Spearman(Delta_k, |Q_k - Q*|), mean over iterations"),
                ("weights_tv_oracle", "mean", "TV(DisCor's weights, the oracle's), mean over iterations")):
            out += [f"## tabular_discor_variants (why exact DisCor trails uniform): {what}", "",
                    per_env_table("tabular_discor_variants", metric, reduce=reduce), ""]
    if (HERE / "tabular_sampled" / "evaluations").is_dir():
        for metric, reduce, what in (
                ("normalized_return_smoothed", "last", "final smoothed normalised return (Fig. 5, 10)"),
                ("value_error", "last", "final value error E_k"),
                ("value_error", "mean", "value error E_k, mean over the 300 iterations")):
            for entropy, mdps in (("0.01", "3 MDPs"), ("0.1", "2 MDPs")):
                out += [f"## tabular_sampled (sampled mode, {mdps}, entropy {entropy}): {what}", "",
                        per_env_table("tabular_sampled", metric, ["uniform", "per", "discor", "discor_oracle"],
                                      reduce=reduce, part=f"alpha={entropy}"), ""]
    if (HERE / "tabular_motivation" / "evaluations").is_dir():
        for metric in ("value_error", "return_mean"):
            out += [f"## tabular_motivation (Fig. 3, grid16randomobs): final {metric}", "",
                    per_env_table("tabular_motivation", metric, mean_over_envs=False), ""]
    if (HERE / "quickstart" / "evaluations").is_dir():
        for metric in ("return_mean", "mc_q_abs_error", "mc_delta_mean", "mc_delta_covers_frac", "mc_delta_spearman"):
            out += [f"## quickstart (Pendulum, 6000 steps): final {metric}", "",
                    per_env_table("quickstart", metric, mean_over_envs=False), ""]
    if (HERE / "gym_noisy" / "evaluations").is_dir():
        steps = read_evaluations(HERE / "gym_noisy").groupby("env")["step"].max()
        budget = ", ".join(f"{env} {int(s) // 1000}k" for env, s in steps.items())  # each env's own budget
        for metric, reduce, what in (
                ("return_mean", "last", f"final clean-reward evaluation return ({budget} steps)"),
                ("return_mean", "mean", f"clean-reward evaluation return, mean over the evaluations (0 to {budget})"),
                ("mc_q_abs_error", "last", "final mean |Q - G| (Monte-Carlo check)"),
                ("mc_delta_covers_frac", "last", "final fraction with Delta >= |Q - G|")):
            out += [f"## gym_noisy (Fig. 15, r + N(0, 1)): {what}", "",
                    per_env_table("gym_noisy", metric, mean_over_envs=False, reduce=reduce), ""]
    if (HERE / "gym" / "evaluations").is_dir():
        for metric, reduce, what in (
                ("return_mean", "last", "final evaluation return (50k steps)"),
                ("return_mean", "mean", "evaluation return, mean over the 6 evaluations (0-50k)")):
            out += [f"## gym (Fig. 15, clean reward): {what}", "",
                    per_env_table("gym", metric, mean_over_envs=False, reduce=reduce), ""]
    if (HERE / "gym_noisy" / "evaluations").is_dir():
        t = read_evaluations(HERE / "gym_noisy")
        t = t[t["step"] <= 50000]
        labels = short_labels(t["config"].unique())
        at = t[t["step"] == 50000].set_index(["env", "config", "seed"])["return_mean"]
        mean = t.groupby(["env", "config", "seed"])["return_mean"].mean()
        out += ["## gym_noisy at the clean control's budget (50k steps): evaluation return at 50k, and its mean "
                "over the 6 evaluations 0-50k", "", "| env | configuration | n | at 50k | mean 0-50k |",
                "|---|---|---|---|---|"]
        out += [f"| {env} | {labels[c]} | {mean[env, c].size} | {cell(at[env, c])} | {cell(mean[env, c])} |"
                for env in sorted(t["env"].unique()) for c in sorted(labels, key=labels.get)
                if (env, c) in mean.index.droplevel("seed")]
        out += [""]
    out += provenance()
    if (HERE / "tabular_tree" / "solve.md").is_file():
        out += ["## tabular_tree (Theorem 2.1): FQI iterations until solved", "",
                (HERE / "tabular_tree" / "solve.md").read_text(), ""]
    print("\n".join(out))


if __name__ == "__main__":
    main()
