"""The record's figures, one per paper figure (`python results/paper_figures.py` writes
results/figures/*.png and *.pdf from the run files; never edited by hand). Every method has one
display name and one colour in every figure; each panel shows at most 8 series; one entropy per
row; value errors on log axes; bands and error bars are the 95% Student t interval of the mean
over seeds, and each figure says n and that."""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Dict, List, Tuple

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy import stats  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from record_runs import DISCOR, FQI, HERE, MDPS, ORACLE, _matches, per_seed, runs_of, w  # noqa: E402

from discor_platform.analysis.solve import solved_at  # noqa: E402

OUT = HERE / "figures"
# Okabe-Ito (colour-blind safe); one colour per method in every figure
METHODS: Dict[str, Tuple[str, str]] = {  # key -> (display name, colour)
    "onpolicy": ("On-policy", "#E69F00"), "replay": ("Replay", "#56B4E9"), "uniform": ("Uniform", "#009E73"),
    "per": ("PER", "#CC79A7"), "discor": ("DisCor", "#D55E00"), "discor_oracle": ("DisCor (oracle)", "#0072B2"),
    "discor_bound": ("DisCor, Δ₀ from the reward bound", "#999999"),
    "discor_mean_exponent": ("DisCor, τ = mean exponent (earlier rule)", "#000000"),
    "discor_oracle_mean_exponent": ("DisCor (oracle), τ = mean exponent (earlier rule)", "#7F3C8D"),
}
EXACT = {"onpolicy": w("onpolicy"), "replay": w("replay"), "uniform": w("uniform"), "per": w("per"),
         "discor": DISCOR, "discor_oracle": ORACLE,
         "discor_bound": {**DISCOR, "algo.weighting.delta_init": "reward_bound"},
         "discor_mean_exponent": {**DISCOR, "algo.weighting.tau_rule": "mean_exponent"},
         "discor_oracle_mean_exponent": {**ORACLE, "algo.weighting.tau_rule": "mean_exponent"}}
SIX = ["onpolicy", "replay", "uniform", "per", "discor", "discor_oracle"]
INTERVAL = "mean and 95% Student t interval over seeds"
FLOOR = 1e-4  # value errors below it are drawn at it (log axes)

plt.rcParams.update({"font.size": 9, "axes.titlesize": 9, "legend.fontsize": 8, "figure.dpi": 100,
                     "pdf.fonttype": 42, "text.usetex": False})


def t_interval(values: np.ndarray, axis: int = 0) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    values = np.asarray(values, float)
    n = values.shape[axis]
    mean = values.mean(axis)
    if n < 2:
        return mean, mean, mean
    half = stats.t.ppf(0.975, n - 1) * values.std(axis, ddof=1) / np.sqrt(n)
    return mean, mean - half, mean + half


def band(v: np.ndarray, log: bool, share: bool = False):
    """(mean, lo, hi) over seeds: on a log axis the geometric mean and the t interval of log10 values
    (floored at FLOOR), otherwise the t interval, clipped to [0, 1] for a share."""
    if log:
        mean, lo, hi = (10 ** x for x in t_interval(np.log10(np.maximum(v, FLOOR))))
        return mean, np.maximum(lo, FLOOR), hi
    mean, lo, hi = t_interval(v)
    return (mean, np.clip(lo, 0, 1), np.clip(hi, 0, 1)) if share else (mean, lo, hi)


def curves(exp: str, selector: dict, env: str, metric: str, key: str = "env") -> Tuple[np.ndarray, np.ndarray]:
    """(steps, [seeds, steps]) of ``metric`` for the runs matching ``selector`` on ``env``."""
    rows = []
    for r in runs_of(exp):
        where = str(r.config.get("env.depth")) if key == "depth" else r.label["env"]
        if where == env and _matches(r, selector):
            ev = r.eval[r.eval[metric].notna()].sort_values("step")
            rows.append(ev.set_index("step")[metric].astype(float))
    if not rows:
        return np.array([]), np.empty((0, 0))
    steps = sorted(set.intersection(*(set(s.index) for s in rows)))
    return np.array(steps), np.stack([s.loc[steps].to_numpy() for s in rows])


def legend_outside(fig, handles, labels, n_note: str) -> None:
    fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=min(len(labels), 4),
               frameon=False, title=n_note)


def save(fig, name: str) -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    fig.savefig(OUT / f"{name}.png", dpi=150, bbox_inches="tight", metadata={"Software": None})
    fig.savefig(OUT / f"{name}.pdf", bbox_inches="tight", metadata={"CreationDate": None, "Producer": None})
    plt.close(fig)


def curve_grid(exp: str, methods: List[str], selectors: Dict[str, dict], envs: List[str], metric: str,
               ylabel: str, name: str, log: bool, title: str, entropies=(0.01, 0.1), key: str = "env",
               xlabel: str = "FQI iteration k", share: bool = False) -> None:
    """``share``: the metric is a fraction, its bands clipped to [0, 1]."""
    fig, axes = plt.subplots(len(entropies), len(envs), figsize=(2.0 * len(envs) + 0.6, 1.9 * len(entropies)),
                             squeeze=False, sharex=True, constrained_layout=True)
    handles, labels, ns = {}, {}, set()
    for i, e in enumerate(entropies):
        for j, env in enumerate(envs):
            ax = axes[i, j]
            for m in methods:
                sel = {**selectors[m], "algo.alpha": e} if e is not None else selectors[m]
                steps, v = curves(exp, sel, env, metric, key)
                if not len(steps):
                    continue
                mean, lo, hi = band(v, log, share)
                name_, colour = METHODS[m]
                line, = ax.plot(steps, mean, color=colour, lw=1.2)
                ax.fill_between(steps, lo, hi, color=colour, alpha=0.2, lw=0)
                handles[m], labels[m] = line, name_
                ns.add(v.shape[0])
            if log:
                ax.set_yscale("log")
            if share:
                ax.set_ylim(-0.03, 1.03)
            if i == 0:
                ax.set_title(env)
            if j == 0:
                ax.set_ylabel((f"entropy {e}\n" if e is not None else "") + ylabel)
            if i == len(entropies) - 1:
                ax.set_xlabel(xlabel)
    fig.suptitle(title)
    order = [m for m in methods if m in handles]
    what = ("geometric mean and 95% Student t interval of log10 over seeds" if log else INTERVAL)
    legend_outside(fig, [handles[m] for m in order], [labels[m] for m in order],
                   f"n = {'/'.join(map(str, sorted(ns)))} seeds; {what}")
    save(fig, name)


def motivation(name: str) -> None:
    """Fig. 3 on grid16randomobs: E_k with the (256, 256) MLP and with the tabular representation."""
    fig, axes = plt.subplots(2, 2, figsize=(6.4, 4.2), sharex=True, constrained_layout=True)
    handles, ns = {}, set()
    for i, e in enumerate((0.01, 0.1)):
        for j, network in enumerate(("mlp", "tabular")):
            ax = axes[i, j]
            for m in ("onpolicy", "replay", "uniform"):
                sel = {"algo.weighting.name": m, "algo.network": network, "algo.legacy_rtol_latch": True,
                       "algo.alpha": e}
                steps, v = curves("tabular_motivation", sel, "grid16randomobs", "value_error")
                if not len(steps):
                    continue
                ns.add(v.shape[0])
                mean, lo, hi = band(v, log=True)
                line, = ax.plot(steps, mean, color=METHODS[m][1], lw=1.2)
                ax.fill_between(steps, lo, hi, color=METHODS[m][1], alpha=0.2, lw=0)
                handles[METHODS[m][0]] = line
            if not ax.lines:
                ax.text(0.5, 0.5, "not run", transform=ax.transAxes, ha="center", va="center", color="grey")
            ax.set_yscale("log")
            if i == 0:
                ax.set_title({"mlp": "(256, 256) MLP", "tabular": "tabular (one-hot) representation"}[network])
            if j == 0:
                ax.set_ylabel(f"entropy {e}\nvalue error E_k (log scale)")
            if i == 1:
                ax.set_xlabel("FQI iteration k")
    fig.suptitle("Fig. 3: exact FQI on grid16randomobs, value error")
    legend_outside(fig, list(handles.values()), list(handles),
                   f"n = {'/'.join(map(str, sorted(ns)))} seeds; geometric mean and 95% Student t interval of log10 "
                   f"over seeds; values below {FLOOR:g} drawn at it")
    save(fig, name)


def final_bars(name: str) -> None:
    """Fig. 5: the final smoothed normalised return per MDP and over the 8, one entropy per row."""
    fig, axes = plt.subplots(2, 1, figsize=(12, 5.2), sharex=True)
    groups = MDPS + ["mean over 8 MDPs"]
    width = 0.8 / len(SIX)
    ns = set()
    for ax, e in zip(axes, (0.01, 0.1)):
        for k, m in enumerate(SIX):
            sel = {**EXACT[m], "algo.alpha": e}
            for g, env in enumerate(groups):
                envs = MDPS if env.startswith("mean") else [env]
                v = per_seed("tabular_exact", sel, "normalized_return_smoothed", "final", envs)
                x = g + (k - (len(SIX) - 1) / 2) * width
                if not len(v):
                    ax.text(x, 0.02, "not run", rotation=90, ha="center", va="bottom", fontsize=6)
                    continue
                ns.add(len(v))
                mean, lo, hi = t_interval(v)
                ax.bar(x, mean, width, color=METHODS[m][1], label=METHODS[m][0] if g == 0 else None)
                ax.errorbar(x, mean, yerr=[[mean - lo], [hi - mean]], color="black", lw=0.8, capsize=1.5)
                ax.plot([x - width / 2, x + width / 2], [mean, mean], color="black", lw=0.8)  # a zero is a line
        ax.axhline(0, color="grey", lw=0.5)
        ax.set_ylabel("final smoothed\nnormalised return")
        ax.set_title(f"entropy {e}")
        ax.set_ylim(-0.15, 1.25)
    axes[-1].set_xticks(range(len(groups)))
    axes[-1].set_xticklabels(groups, rotation=20, ha="right")
    h, lab = axes[0].get_legend_handles_labels()
    fig.suptitle("Exact FQI, 300 iterations: final smoothed normalised return (paper Fig. 5)", y=1.0)
    legend_outside(fig, h, lab, f"n = {'/'.join(map(str, sorted(ns)))} seeds; {INTERVAL}; "
                                "a bar of height 0 is drawn as a line, a configuration not run says so")
    save(fig, name)


def tree(name: str) -> None:
    """Theorem 2.1: iterations until the normalised return stays >= 0.9, against the depth."""
    fig, ax = plt.subplots(figsize=(5, 3.2))
    depths = [3, 4, 5, 6, 7, 8]
    budget = 300
    ns = set()
    methods = ["onpolicy", "replay", "discor", "discor_oracle", "discor_mean_exponent", "discor_oracle_mean_exponent"]
    for k, m in enumerate(methods):
        sel = {**FQI, "algo.weighting.name": m} if m in ("onpolicy", "replay") else EXACT[m]
        med, q1, q3, xs = [], [], [], []
        for d in depths:
            it = []
            for r in runs_of("tabular_tree"):
                if str(r.config.get("env.depth")) == str(d) and _matches(r, sel):
                    ev = r.eval[r.eval["normalized_return"].notna()].sort_values("step")
                    it.append(solved_at(ev["step"].to_numpy(), ev["normalized_return"].to_numpy(float), ">=", 0.9))
            if not it:
                continue
            ns.add(len(it))
            it = np.minimum(np.array(it), budget + 1)
            xs.append(d + (k - (len(methods) - 1) / 2) * 0.06)
            med.append(np.median(it))
            q1.append(np.percentile(it, 25))
            q3.append(np.percentile(it, 75))
        if xs:
            med, q1, q3 = map(np.array, (med, q1, q3))
            ax.errorbar(xs, med, yerr=[med - q1, q3 - med], color=METHODS[m][1], marker="o", ms=3, lw=1,
                        capsize=2, label=METHODS[m][0])
    ax.axhline(budget + 1, color="grey", ls="--", lw=0.8)
    ax.text(3, budget + 1, " never solved in 300 (censored)", va="bottom", fontsize=7, color="grey")
    ax.set_yscale("log")
    ax.set_xlabel("tree depth")
    ax.set_ylabel("FQI iterations until the normalised\nreturn stays >= 0.9")
    ax.set_title("Tree MDP (Theorem 2.1): iterations to solve")
    h, lab = ax.get_legend_handles_labels()
    legend_outside(fig, h, lab, f"n = {'/'.join(map(str, sorted(ns)))} seeds; median and interquartile range")
    save(fig, name)


def gym(name: str) -> None:
    """Fig. 15: the clean-reward evaluation return of SAC, PER-SAC and DisCor-SAC."""
    panels = [("gym_noisy", "halfcheetah", "HalfCheetah-v5, reward + N(0, 1)"),
              ("gym", "halfcheetah", "HalfCheetah-v5, clean reward"),
              ("gym_noisy", "hopper", "Hopper-v5, reward + N(0, 1)")]
    names = {"uniform": ("SAC", "uniform"), "per": ("PER-SAC", "per"), "discor": ("DisCor-SAC", "discor")}
    fig, axes = plt.subplots(1, len(panels), figsize=(10, 2.8), squeeze=False)
    handles, ns = {}, set()
    for ax, (exp, env, title) in zip(axes[0], panels):
        for m, (label, colour_key) in names.items():
            steps, v = curves(exp, {"algo.weighting.name": m}, env, "return_mean")
            if not len(steps):
                continue
            ns.add(v.shape[0])
            mean, lo, hi = t_interval(v)
            line, = ax.plot(steps, mean, color=METHODS[colour_key][1], lw=1.2)
            ax.fill_between(steps, lo, hi, color=METHODS[colour_key][1], alpha=0.2, lw=0)
            handles[label] = line
        ax.set_title(title)
        ax.set_xlabel("environment steps")
        ax.ticklabel_format(axis="x", style="sci", scilimits=(3, 3))
    axes[0, 0].set_ylabel("evaluation return\n(clean reward, 10 episodes)")
    fig.suptitle("Gym MuJoCo (paper Fig. 15), our budgets (100k and 50k steps of the paper's 1M)", y=1.03)
    legend_outside(fig, list(handles.values()), list(handles),
                   f"n = {'/'.join(map(str, sorted(ns)))} seeds; {INTERVAL}")
    save(fig, name)


def main() -> None:
    motivation("fig3_motivation")
    curve_grid("tabular_exact", SIX, EXACT, MDPS, "value_error", "value error E_k (log scale)",
               "fig4_value_error", True, "Exact FQI: value error E_k per iteration (paper Figs. 4, 11, 12)")
    final_bars("fig5_final_return")
    curve_grid("tabular_exact", ["discor", "discor_bound", "discor_mean_exponent"], EXACT, MDPS, "delta_covers_frac",
               "share of d^πk where\nΔ_k ≥ |Q_k − Q*|", "delta_coverage", False,
               "DisCor's error estimate: where Δ_k bounds the true error (Theorem 3.2)", share=True)
    tree("tree_iterations")
    gym("fig15_gym")


if __name__ == "__main__":
    main()
