"""Paper-style figures, each a function of the tidy tables; PNG and SVG side by side.
Every legend says how many seeds a line pools."""
from __future__ import annotations

import io
import re
from pathlib import Path
from typing import Dict, List

import matplotlib

matplotlib.use("Agg")  # files only, no display
# The same runs give the same files, byte for byte: fixed SVG ids, no creation date.
matplotlib.rcParams["svg.hashsalt"] = "discor_platform"
# Text as <text>, not glyph outlines: editable in a paper's figure, and about half a figure's bytes.
matplotlib.rcParams["svg.fonttype"] = "none"
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from PIL import Image  # noqa: E402  (matplotlib's own dependency)

from discor_platform.analysis.aggregate import seeded_global_rng  # noqa: E402
from discor_platform.metrics import DISCOR_TAU1, WEIGHT_ESS, WEIGHT_TD_CORR  # noqa: E402


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text)[:80]


_PATH_DATA = re.compile(r'(\sd=")([^"]*)(")')
_NUMBER = re.compile(r"-?\d+\.\d+")


def _round_path(m: re.Match) -> str:
    """A path's coordinates to 0.01 pt (matplotlib writes 1e-6 pt): the same picture, ~10% fewer bytes."""
    def short(n: re.Match) -> str:
        v = f"{float(n.group()):.2f}".rstrip("0").rstrip(".")
        return "0" if v == "-0" else v

    return m.group(1) + _NUMBER.sub(short, m.group(2)) + m.group(3)


def _save(fig, out: Path, name: str, svg: bool = True) -> List[str]:
    out.mkdir(parents=True, exist_ok=True)
    width = fig.get_size_inches()[0]
    dpi = 110 if width <= 8 else 80  # wide panel grids: ~1200 px across is plenty on screen
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight", metadata={"Date": None})
    # a 256-colour palette: a line plot has few colours, and its PNG is a third of the size
    rgba = Image.open(buf).convert("RGBA")
    rgb = Image.alpha_composite(Image.new("RGBA", rgba.size, "white"), rgba).convert("RGB")
    rgb.quantize(256, method=Image.Quantize.MEDIANCUT).save(out / f"{name}.png", optimize=True)
    if not svg:  # a panel a grid figure repeats, in vector there
        plt.close(fig)
        return [f"{name}.png"]
    text = io.StringIO()
    fig.savefig(text, format="svg", dpi=dpi, bbox_inches="tight", metadata={"Date": None})  # dpi: rasterized bands
    (out / f"{name}.svg").write_text(_PATH_DATA.sub(_round_path, text.getvalue()))
    plt.close(fig)
    return [f"{name}.png", f"{name}.svg"]


def legend(ax, fontsize: int = 8) -> None:
    """Inside the axes for a few lines; to the right of them for many, where it would hide the curves."""
    n = len(ax.get_legend_handles_labels()[0])
    if n > 6:
        ax.legend(fontsize=fontsize - 1, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
    else:
        ax.legend(fontsize=fontsize)


MAX_POINTS = 100  # points drawn per curve


def plot_curves(ax, g: pd.DataFrame, style, band: bool = True, **kw) -> None:
    """One configuration per line in its report colour, mean over seeds with its 95% band."""
    for config, c in g.groupby("config"):
        c = c.sort_values("step")
        n = int(c["n_seeds"].max())
        if len(c) > MAX_POINTS:  # drawn at most MAX_POINTS evaluations apart: the same picture, smaller files
            keep = np.unique(np.r_[np.linspace(0, len(c) - 1, MAX_POINTS).round().astype(int), len(c) - 1])
            c = c.iloc[keep]
        ax.plot(c["step"], c["mean"], color=style.colour[config], label=f"{style.label[config]} (n={n})", **kw)
        if band:  # rasterized in SVG: a band's polygon is most of a curve figure's bytes
            ax.fill_between(c["step"], c["ci_low"], c["ci_high"], color=style.colour[config], alpha=0.2, lw=0,
                            rasterized=True)


def plot_bars(ax, g: pd.DataFrame, style, ticks: bool = True) -> None:
    """Final values per configuration, coloured as its curves; each bar labelled for a legend,
    and with ``ticks`` also under the axis (rotated to stay readable)."""
    g = g.sort_values("config")
    x = np.arange(len(g))
    err = np.stack([g["mean"] - g["ci_low"], g["ci_high"] - g["mean"]])
    labels = [f"{style.label[c]} (n={n})" for c, n in zip(g["config"], g["n_seeds"])]
    for i, (config, label) in enumerate(zip(g["config"], labels)):
        ax.bar(x[i], g["mean"].iloc[i], yerr=err[:, i:i + 1], capsize=3, color=style.colour[config], alpha=0.85,
               label=label)
    if ticks:
        ax.set_xticks(x, labels, fontsize=8, rotation=30, ha="right")
    else:  # a panel of a grid: the grid's legend names the colours
        ax.set_xticks([])
    ax.grid(axis="y", alpha=0.3)


def learning_curves(curves: pd.DataFrame, metric: str, out: Path, style, prefix: str = "curve",
                    svg: bool = True) -> Dict[str, str]:
    """One figure per environment: mean over seeds with a 95% bootstrap band (``svg`` false: PNG only)."""
    figs = {}
    for env, g in curves.groupby("env"):
        fig, ax = plt.subplots(figsize=(6, 4))
        plot_curves(ax, g, style)
        ax.set(xlabel=style.xlabel(env), ylabel=metric.replace("_", " "), title=f"{env}: mean and 95% CI over seeds")
        legend(ax)
        ax.grid(alpha=0.3)
        figs[env] = _save(fig, out, f"{prefix}_{_slug(env)}", svg)[0]
    return figs


def final_bars(summary: pd.DataFrame, metric: str, out: Path, style, prefix: str = "final",
               svg: bool = True) -> Dict[str, str]:
    figs = {}
    for env, g in summary.groupby("env"):
        fig, ax = plt.subplots(figsize=(max(4, 0.9 * len(g) + 1), 3.5))
        plot_bars(ax, g, style)
        ax.set(ylabel=f"final {metric.replace('_', ' ')}", title=f"{env}: final value, 95% CI")
        figs[env] = _save(fig, out, f"{prefix}_{_slug(env)}", svg)[0]
    return figs


def aggregate_intervals(point, interval, n_runs: int, n_tasks: int, out: Path, colors=None) -> str:
    from rliable import plot_utils

    names = sorted(point)
    fig, axes = plot_utils.plot_interval_estimates(point, interval, metric_names=["IQM", "Mean"], algorithms=names,
                                                   colors=colors, xlabel="normalised score", subfigure_width=3.4,
                                                   row_height=0.6)
    fig.suptitle(f"aggregate over {n_tasks} task(s), {n_runs} seeds each (stratified bootstrap 95% CI)",
                 fontsize=9, y=1.2)
    return _save(fig, out, "aggregate_iqm_mean")[0]


def probability_of_improvement(poi, out: Path) -> str:
    point, interval = poi
    pairs = sorted(point)
    fig, ax = plt.subplots(figsize=(6, 0.5 + 0.45 * len(pairs)))
    for i, pair in enumerate(pairs):
        lo, hi = interval[pair][:, 0] if interval[pair].ndim == 2 else interval[pair]
        ax.plot([lo, hi], [i, i], lw=6, alpha=0.5, color="tab:green")
        ax.plot(point[pair], i, "k|", ms=14)
    ax.set_yticks(range(len(pairs)), [p.replace(",", " > ") for p in pairs], fontsize=8)
    ax.axvline(0.5, ls="--", color="grey")
    ax.set(xlim=(0, 1), xlabel="P(X > Y)", title="probability of improvement (95% CI)")
    return _save(fig, out, "probability_of_improvement")[0]


def performance_profiles(matrices, out: Path, colors=None) -> str:
    from rliable import library as rly
    from rliable import plot_utils

    taus = np.linspace(0.0, 1.0, 41)
    with seeded_global_rng():  # its CI bands are a bootstrap too
        profiles, cis = rly.create_performance_profile(matrices, taus)
    fig, ax = plt.subplots(figsize=(5, 3.5))
    # A dash per method: two methods with the same profile would otherwise hide one another.
    dashes = {name: ("-", "--", ":", "-.")[i % 4] for i, name in enumerate(profiles)}
    plot_utils.plot_performance_profiles(profiles, taus, performance_profile_cis=cis, ax=ax, colors=colors,
                                         xlabel=r"normalised score $\tau$",
                                         ylabel=r"fraction of runs with score > $\tau$",
                                         linestyles=dashes, labelsize="medium", ticklabelsize="small")
    legend(ax)
    return _save(fig, out, "performance_profiles")[0]


def discor_diagnostics(train: pd.DataFrame, out: Path, style) -> Dict[str, str]:
    """Temperature, effective sample size, and the correlation of the weights with |TD
    error| over training, per environment (mean over seeds)."""
    figs = {}
    if train.empty or DISCOR_TAU1 not in train:
        return figs
    d = train[train[DISCOR_TAU1].notna()]
    cols = [c for c in (DISCOR_TAU1, WEIGHT_ESS, WEIGHT_TD_CORR) if c in d]
    for env, g in d.groupby("env"):
        fig, axes = plt.subplots(1, len(cols), figsize=(4.5 * len(cols), 3.2), squeeze=False)
        axes = axes[0]  # a list of panels even when a log has tau alone
        for config, c in g.groupby("config"):
            m = c.groupby("step")[cols].mean()
            n = c["seed"].nunique()
            for ax, col in zip(axes, cols):
                ax.plot(m.index, m[col], color=style.colour[config], label=f"{style.label[config]} (n={n})")
        labels = {DISCOR_TAU1: ("temperature tau (error model 1)", f"{env}: DisCor tau"),
                  WEIGHT_ESS: ("ESS / batch", "effective sample size of the weights"),
                  WEIGHT_TD_CORR: ("corr(w, |TD error|) in a batch", "weights against |TD error|")}
        for ax, col in zip(axes, cols):
            ax.set(xlabel=style.xlabel(env), ylabel=labels[col][0], title=labels[col][1])
        for ax in axes:
            ax.grid(alpha=0.3)
        legend(axes[-1], 8)  # one legend: the panels share their lines
        fig.tight_layout()  # y labels clear of the panel to their left
        figs[env] = _save(fig, out, f"discor_{_slug(env)}")[0]
    return figs


def per_task_bars(table: pd.DataFrame, metric: str, out: Path, style) -> Dict[str, str]:
    """Multi-task environments (MT10/MT50): final value per task and configuration, mean
    over seeds with 95% bootstrap CIs."""
    from discor_platform.analysis.aggregate import bootstrap_ci, final_per_task

    figs = {}
    for env, last in final_per_task(table, metric).groupby("env"):
        if last["task"].nunique() < 2:
            continue
        configs, tasks = sorted(last["config"].unique()), sorted(last["task"].unique())
        fig, ax = plt.subplots(figsize=(max(6, 0.5 * len(tasks) * len(configs)), 3.8))
        width = 0.8 / len(configs)
        for j, config in enumerate(configs):
            c = last[last["config"] == config]
            stats = [(c[c["task"] == task]["value"].to_numpy()) for task in tasks]
            means = [v.mean() if len(v) else np.nan for v in stats]
            cis = [bootstrap_ci(v) if len(v) else (np.nan, np.nan) for v in stats]
            err = np.array([[m - lo for m, (lo, _) in zip(means, cis)], [hi - m for m, (_, hi) in zip(means, cis)]])
            n = c["seed"].nunique()
            ax.bar(np.arange(len(tasks)) + j * width, means, width, yerr=err, capsize=2, color=style.colour[config],
                   label=f"{style.label[config]} (n={n})")
        ax.set_xticks(np.arange(len(tasks)) + 0.4 - width / 2, tasks, rotation=60, ha="right", fontsize=7)
        ax.set(ylabel=f"final {metric.replace('_', ' ')}", title=f"{env}: per task, 95% CI over seeds")
        legend(ax, 8)
        figs[env] = _save(fig, out, f"tasks_{_slug(env)}")[0]
    return figs


def mean_over_envs_bars(summary: pd.DataFrame, metric: str, out: Path, style) -> str:
    """The paper's "averaged over environments" bars (e.g. normalised return over the
    tabular MDPs, Fig. 5): per configuration name, the mean over environments of the
    per-environment means, with the spread of those means as whiskers."""
    g = summary.groupby("config")["mean"].agg(["mean", "std", "count"]).reset_index()
    fig, ax = plt.subplots(figsize=(max(4, 0.9 * len(g) + 1), 3.5))
    ax.bar(np.arange(len(g)), g["mean"], yerr=g["std"].fillna(0), capsize=4,
           color=[style.colour[c] for c in g["config"]], alpha=0.85)
    ax.set_xticks(np.arange(len(g)), [f"{style.label[c]} ({n} envs)" for c, n in zip(g["config"], g["count"])],
                  fontsize=8, rotation=30, ha="right")
    ax.set(ylabel=f"final {metric.replace('_', ' ')}", title=f"{metric}: mean over environments (whiskers: std)")
    ax.grid(axis="y", alpha=0.3)
    return _save(fig, out, f"final_{_slug(metric)}_mean_over_envs")[0]
