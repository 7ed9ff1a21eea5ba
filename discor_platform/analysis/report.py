"""The results stage: collect every run below the paths, aggregate over seeds, write the tidy
tables, summary tables, figures and the offline dashboard ``index.html``. Its command is
``python -m discor_platform.report <run or sweep dirs...> [--out results/<name>]`` (report.py)."""
from __future__ import annotations

import argparse
import math
import os
import shutil
import sys
from pathlib import Path
from typing import List, Optional

from discor_platform.analysis import aggregate as agg
from discor_platform.analysis import dashboard, figures, panels, summary_table
from discor_platform.analysis.style import Style, x_unit
from discor_platform.analysis.collect import collect, config_names, differences, extra_metrics, tidy_eval, tidy_train
from discor_platform.analysis.tidy_file import write_evaluations


# Above this many evaluation rows the report says what it is doing (a 10^6-row table takes ~20 s).
LONG_INPUT_ROWS = 100_000


class _Isolated:
    """Draws each figure on its own: one that fails (a run's odd value, a matplotlib error) is
    listed in the dashboard with its reason, and the rest of the report is still written."""

    def __init__(self):
        self.failed: List[dict] = []

    def __call__(self, what: str, draw, *args, default=None, **kwargs):
        import matplotlib.pyplot as plt

        try:
            return draw(*args, **kwargs)
        except Exception as err:  # noqa: BLE001 (any failure of one figure; listed, not raised)
            plt.close("all")
            reason = str(err).splitlines()[0] if str(err) else "no message"
            self.failed.append({"path": what, "reason": f"{type(err).__name__}: {reason}"})
            print(f"discor_platform.report: warning: figure '{what}' not drawn ({type(err).__name__}: {reason})",
                  file=sys.stderr)
            return default


def report(paths: List[Path], out: Path, title: Optional[str] = None, quiet: bool = False,
           nontrivial: float = 0.0, compress: bool = False, live: Optional[float] = None) -> Path:
    """``live``: the page is rewritten every this many seconds (report --watch): it says so and reloads."""
    runs, skipped = collect(paths)
    say = _progress(quiet)
    out = Path(out)
    fig_dir = out / "figures"
    shutil.rmtree(fig_dir, ignore_errors=True)  # idempotent: figures of vanished runs go too
    out.mkdir(parents=True, exist_ok=True)
    table = tidy_eval(runs)
    long_input = len(table) > LONG_INPUT_ROWS
    if long_input:
        say(f"{len(table):,} evaluation rows from {len(runs)} runs: writing the tidy table")
    write_evaluations(table, out, compress)
    train = tidy_train(runs)
    figs, summ, finals = [], None, {}
    metric = agg.metric_of(table)
    units = {r.label["env"]: x_unit(r.label["suite"], str(r.config.get("trainer.source", "online"))) for r in runs}
    style = Style(list(config_names(runs).values()), units)

    safe = _Isolated()

    def grid(file, caption):
        if file:
            figs.append({"file": file, "caption": caption})

    def per_env(what, draw, frame, *args, caption, **kwargs):
        """One figure per environment, each drawn on its own (a failure costs that panel only)."""
        parts = frame.groupby("env") if "env" in frame else [("*", frame)]
        for env, part in parts:
            for env, f in safe(f"{env}: {what}", draw, part, *args, default={}, **kwargs).items():
                figs.append({"file": f, "env": env, "suite": suite_of[env], "caption": caption(env)})

    suite_of = {r.label["env"]: r.label["suite"] for r in runs}
    if not table.empty:
        if long_input:
            say("aggregating over seeds")
        curves = agg.learning_curves(table, metric)
        final = agg.final_scores(table, metric)
        summ = agg.summary(final)
        counts = agg.nontrivial_tasks(table, metric, nontrivial)
        if not counts.empty:
            summ = summ.merge(counts, on=["env", "config"], how="left")
        summ.to_csv(out / "summary.csv", index=False)
        (out / "summary.md").write_text(agg.summary_markdown(summ, metric))
        finals = {(r.config_id, int(r.seed)): r.value for r in final.itertuples()}
        if long_input:
            say("drawing the figures")
        main_grid = safe(f"grid_curve_{metric}", panels.curve_grid, curves, metric, fig_dir, style,
                         f"grid_curve_{metric}")
        grid(main_grid, f"{metric}: every environment")
        grid(safe(f"grid_final_{metric}", panels.final_grid, summ, metric, fig_dir, style, f"grid_final_{metric}"),
             f"final {metric}: every environment")
        svg = main_grid is None  # several environments: the grids hold each panel in vector, the dashboard its PNG
        per_env("learning curves", figures.learning_curves, curves, metric, fig_dir, style, svg=svg,
                caption=lambda env: f"{env}: learning curves")
        per_env(f"final {metric}", figures.final_bars, summ, metric, fig_dir, style, svg=svg,
                caption=lambda env: f"{env}: final {metric}")
        for extra in extra_metrics(runs):
            e_curves = agg.learning_curves(table, extra)
            e_summary = agg.summary(agg.final_scores(table, extra))
            e_summary.to_csv(out / f"summary_{extra}.csv", index=False)
            curve_grid = safe(f"grid_curve_{extra}", panels.curve_grid, e_curves, extra, fig_dir, style,
                              f"grid_curve_{extra}")
            grid(curve_grid, f"{extra}: every environment")
            grid(safe(f"grid_final_{extra}", panels.final_grid, e_summary, extra, fig_dir, style,
                      f"grid_final_{extra}"), f"final {extra}: every environment")
            if e_summary["env"].nunique() > 1:
                grid(safe(f"final {extra}, mean over environments", figures.mean_over_envs_bars, e_summary, extra,
                          fig_dir, style), f"final {extra}, mean over environments")
            if curve_grid:  # several environments: their grids show every panel (a report stays small)
                continue
            per_env(extra, figures.learning_curves, e_curves, extra, fig_dir, style, prefix=f"curve_{extra}",
                    caption=lambda env, extra=extra: f"{env}: {extra}")
            per_env(f"final {extra}", figures.final_bars, e_summary, extra, fig_dir, style, prefix=f"final_{extra}",
                    caption=lambda env, extra=extra: f"{env}: final {extra}")
        for f, caption in safe("error tracking", panels.error_tracking, table, fig_dir, style, default=[]):
            figs.append({"file": f, "caption": caption})
        per_env(f"final {metric} per task", figures.per_task_bars, table, metric, fig_dir, style,
                caption=lambda env: f"{env}: final {metric} per task")
        per_env("DisCor temperature and ESS", figures.discor_diagnostics, train, fig_dir, style,
                caption=lambda env: f"{env}: DisCor temperature and ESS")
        matrices = agg.score_matrices(final)
        if matrices:
            matrices = {style.label[k]: v for k, v in matrices.items()}
            point, interval, poi = agg.rliable_aggregates(matrices)
            n_runs, n_tasks = next(iter(matrices.values())).shape
            by_label = {style.label[c]: col for c, col in style.colour.items()}
            caption = "IQM and mean of min-max normalised final scores across tasks"
            grid(safe(caption, figures.aggregate_intervals, point, interval, n_runs, n_tasks, fig_dir, by_label),
                 caption)
            grid(safe("performance profiles", figures.performance_profiles, matrices, fig_dir, by_label),
                 "performance profiles")
            if poi:
                grid(safe("probability of improvement", figures.probability_of_improvement, poi, fig_dir),
                     "probability of improvement of DisCor")
    names, differs = config_names(runs), differences(runs)
    rows = []
    for r in runs:
        last = r.eval["step"].max()
        value = finals.get((r.config_id, int(r.label["seed"])))
        rows.append({**r.label, "path": r.path, "status": r.status, "config_name": names[r.config_id],
                     "config": r.config, "last_step": int(last), "differs": differs[r.config_id],
                     "final": "" if value is None else f"{value:.4g}"})
    listed = [{"path": os.path.relpath(s.path, out), "reason": s.reason} for s in skipped]
    partly = [{"path": os.path.relpath(r.path, out), "reason": note} for r in runs for note in r.notes]
    unknown = {"step": "?", "quantity": "?"}
    diverged = [{"path": os.path.relpath(r.path, out),
                 "reason": "at step {step}: {quantity} not finite".format(**r.info.get("diverged", unknown))}
                for r in runs if r.status == "diverged"]
    summary_html = summary_table.to_html(summ, metric, summary_table.setup(runs))
    glossary = summary_table.glossary_html(list(table.columns) + list(train.columns))
    index = dashboard.write(out, rows, figs, listed, summary_html, title or f"discor_platform results: {out.name}",
                            partly_read=partly, diverged=diverged, failed_figures=safe.failed, live=live,
                            glossary_html=glossary)
    if not quiet:
        also = f" ({len(partly)} partly read)" if partly else ""
        also += f" ({len(diverged)} diverged)" if diverged else ""
        also += f" ({len(safe.failed)} figures not drawn)" if safe.failed else ""
        print(f"discor_platform.report: {len(runs)} runs{also}, {len(skipped)} skipped -> {index}")
    return index


def _progress(quiet: bool):
    def say(message: str) -> None:
        if not quiet:
            print(f"discor_platform.report: {message} ...", file=sys.stderr, flush=True)
    return say


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python -m discor_platform.report", description=__doc__.split("\n\n")[0])
    p.add_argument("paths", nargs="+", type=Path, help="run directories or folders holding them")
    p.add_argument("--out", type=Path, default=Path("results") / "report",
                   help="output folder (default results/report)")
    p.add_argument("--title")
    p.add_argument("--nontrivial", type=float, default=0.0,
                   help="multi-task envs: count tasks whose mean final value exceeds this (default 0: any success)")
    p.add_argument("--compress", action="store_true",
                   help="write the tidy table as evaluations/<env>.csv.gz (for a committed results record)")
    p.add_argument("--watch", action="store_true",
                   help="rewrite the report every --every seconds while runs train, until they (and the sweep "
                        "folders given) have ended; the page reloads itself")
    p.add_argument("--every", type=float, default=30.0, help="--watch: seconds between reports (default 30)")
    a = p.parse_args(argv)
    if not (math.isfinite(a.every) and a.every > 0):
        print(f"discor_platform.report: error: --every must be a number of seconds > 0, got {a.every:g}",
              file=sys.stderr)
        return 2
    missing = [str(x) for x in a.paths if not x.exists()]
    if missing:
        print(f"discor_platform.report: error: no such path: {', '.join(missing)}", file=sys.stderr)
        return 2
    if a.out.exists() and not a.out.is_dir():
        print(f"discor_platform.report: error: --out {a.out} is a file, not a folder; pass a folder", file=sys.stderr)
        return 2
    if a.watch:
        from discor_platform.analysis.watch import sweep_folders, watch

        own = [s / "report" for s in sweep_folders(a.paths)]
        if any(a.out.resolve() == o.resolve() for o in own):
            print(f"discor_platform.report: error: --out {a.out} is where the sweep writes its own report when it "
                  "ends; watch into another folder (e.g. --out live)", file=sys.stderr)
            return 2
        try:
            watch(a.paths, a.out, lambda folder, live: report(a.paths, folder, a.title, quiet=True,
                                                              nontrivial=a.nontrivial, compress=a.compress,
                                                              live=live), a.every)
        except KeyboardInterrupt:  # a second Ctrl-C, during the last report
            print("discor_platform.report: stopped", file=sys.stderr)
            return 130
    else:
        report(a.paths, a.out, a.title, nontrivial=a.nontrivial, compress=a.compress)
    return 0


if __name__ == "__main__":
    sys.exit(main())
