"""Figures laid out as the paper's: one panel per environment side by side (the 8 tabular
MDPs of Fig. 4/5, the Gym tasks of Fig. 15 in a row) with one legend, and DisCor's error
estimate beside the error it estimates."""
from __future__ import annotations

import math
from pathlib import Path
from typing import List, Optional

import matplotlib.pyplot as plt
import pandas as pd

from discor_platform.analysis import aggregate as agg
from discor_platform.analysis.figures import _save, _slug, plot_bars, plot_curves
from discor_platform import metrics as m


def _grid(n: int, width: float = 3.6, height: float = 2.9):
    cols = min(4, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(width * cols, height * rows), squeeze=False)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    return fig, axes.ravel()[:n]


def _legend(fig, axes) -> None:
    """One legend for the grid; the seed counts, which differ between panels, go in the title."""
    handles = {}
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab.split(" (n=")[0], h)
    # as many columns as the figure's width holds at this font (~12 characters an inch)
    longest = max((len(lab) for lab in handles), default=1)
    ncol = max(1, min(6, len(handles), int(fig.get_size_inches()[0] * 12 / (longest + 4))))
    fig.legend(list(handles.values()), list(handles), loc="upper center", ncol=ncol, fontsize=8,
               bbox_to_anchor=(0.5, 0.0), frameon=False)


def _seeds(frame: pd.DataFrame) -> str:
    lo, hi = int(frame["n_seeds"].min()), int(frame["n_seeds"].max())
    return f"n = {lo} seeds per line" if lo == hi else f"n = {lo}-{hi} seeds per line"


def curve_grid(curves: pd.DataFrame, metric: str, out: Path, style, name: str) -> Optional[str]:
    envs = sorted(curves["env"].unique())
    if len(envs) < 2:
        return None
    fig, axes = _grid(len(envs))
    for ax, env in zip(axes, envs):
        plot_curves(ax, curves[curves["env"] == env], style)
        ax.set(title=env, xlabel=style.xlabel(env), ylabel=metric.replace("_", " "))
        ax.grid(alpha=0.3)
    _legend(fig, axes)
    fig.suptitle(f"{metric.replace('_', ' ')}: mean and 95% bootstrap CI over seeds ({_seeds(curves)})", y=1.0)
    fig.tight_layout()
    return _save(fig, out, name)[0]


def final_grid(summary: pd.DataFrame, metric: str, out: Path, style, name: str) -> Optional[str]:
    envs = sorted(summary["env"].unique())
    if len(envs) < 2:
        return None
    fig, axes = _grid(len(envs), height=3.3)
    for ax, env in zip(axes, envs):
        plot_bars(ax, summary[summary["env"] == env], style, ticks=False)
        ax.set(title=env, ylabel=f"final {metric.replace('_', ' ')}")
    _legend(fig, axes)
    fig.suptitle(f"final {metric.replace('_', ' ')}: mean and 95% bootstrap CI over seeds ({_seeds(summary)})",
                 y=1.0)
    fig.tight_layout()
    return _save(fig, out, name)[0]


# (measured error, DisCor's estimate of it, rank correlation, upper-bound fraction)
ERROR_PAIRS = [("value_error", "delta_value_error", "delta_spearman", "delta_covers_frac"),
               (m.MC_Q_ABS_ERROR, m.MC_DELTA_MEAN, m.MC_DELTA_SPEARMAN, m.MC_DELTA_COVERS_FRAC)]


def error_tracking(table: pd.DataFrame, out: Path, style) -> List[tuple]:
    """Per environment with an error estimate: the true (or Monte-Carlo) error and Delta
    over training, side by side, with their rank correlation and how often Delta bounds it."""
    figs = []
    for true_col, est_col, rho_col, cover_col in ERROR_PAIRS:
        if est_col not in table or table[est_col].notna().sum() == 0:
            continue
        rows = table[table[est_col].notna()]
        configs = set(rows["config"])
        t = table[table["config"].isin(configs)]
        curves = {c: agg.learning_curves(t, c) for c in (true_col, est_col, rho_col, cover_col)}
        envs = sorted(rows["env"].unique())
        fig, axes = plt.subplots(len(envs), 3, figsize=(13, 3.1 * len(envs)), squeeze=False)
        for row, env in zip(axes, envs):
            at = {k: v[v["env"] == env] for k, v in curves.items()}
            plot_curves(row[0], at[true_col], style, band=False)
            plot_curves(row[0], at[est_col], style, band=False, ls="--")
            row[0].set(title=f"{env}: error (solid) and Delta (dashed)", ylabel="error", yscale="symlog")
            plot_curves(row[1], at[rho_col], style)
            row[1].set(title="Spearman(Delta, error)", ylim=(-1.05, 1.05))
            plot_curves(row[2], at[cover_col], style)
            row[2].set(title="fraction with Delta >= error", ylim=(-0.02, 1.02))
            for ax in row:
                ax.set_xlabel(style.xlabel(env))
                ax.grid(alpha=0.3)
        _legend(fig, axes.ravel())
        fig.tight_layout()
        kind = "true error |Q - Q*|" if true_col == "value_error" else "Monte-Carlo error |Q - G|"
        figs.append((_save(fig, out, f"delta_vs_{_slug(true_col)}")[0], f"DisCor's Delta against the {kind}"))
    return figs
