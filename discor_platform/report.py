"""``python -m discor_platform.report <run or sweep dirs...> [--out results/<name>]``:
collect every run below the paths, aggregate over seeds, write the tidy tables, summary
tables, figures and the offline dashboard ``index.html``."""
from __future__ import annotations

import argparse
import os
import shutil
import sys
from pathlib import Path
from typing import List, Optional

from discor_platform.analysis import aggregate as agg
from discor_platform.analysis import dashboard, figures, panels
from discor_platform.analysis.style import Style, x_unit
from discor_platform.analysis.collect import collect, config_names, differences, extra_metrics, tidy_eval, tidy_train
from discor_platform.analysis.tidy_file import write_evaluations


def report(paths: List[Path], out: Path, title: Optional[str] = None, quiet: bool = False,
           nontrivial: float = 0.0, compress: bool = False) -> Path:
    runs, skipped = collect(paths)
    out = Path(out)
    fig_dir = out / "figures"
    shutil.rmtree(fig_dir, ignore_errors=True)  # idempotent: figures of vanished runs go too
    out.mkdir(parents=True, exist_ok=True)
    table = tidy_eval(runs)
    write_evaluations(table, out, compress)
    train = tidy_train(runs)
    figs, summary_md, finals = [], "no finished evaluations yet\n", {}
    metric = agg.metric_of(table)
    style = Style(list(config_names(runs).values()),
                  {r.label["env"]: x_unit(r.label["suite"], str(r.config.get("trainer.source", "online"))) for r in runs})

    def grid(file, caption):
        if file:
            figs.append({"file": file, "caption": caption})

    if not table.empty:
        curves = agg.learning_curves(table, metric)
        final = agg.final_scores(table, metric)
        summ = agg.summary(final)
        counts = agg.nontrivial_tasks(table, metric, nontrivial)
        if not counts.empty:
            summ = summ.merge(counts, on=["env", "config"], how="left")
        summ.to_csv(out / "summary.csv", index=False)
        summary_md = agg.summary_markdown(summ, metric)
        (out / "summary.md").write_text(summary_md)
        finals = {(r.config_id, int(r.seed)): r.value for r in final.itertuples()}
        suite_of = {r.label["env"]: r.label["suite"] for r in runs}
        main_grid = panels.curve_grid(curves, metric, fig_dir, style, f"grid_curve_{metric}")
        grid(main_grid, f"{metric}: every environment")
        grid(panels.final_grid(summ, metric, fig_dir, style, f"grid_final_{metric}"), f"final {metric}: every environment")
        svg = main_grid is None  # several environments: the grids hold each panel in vector, the dashboard its PNG
        for env, f in figures.learning_curves(curves, metric, fig_dir, style, svg=svg).items():
            figs.append({"file": f, "env": env, "suite": suite_of[env], "caption": f"{env}: learning curves"})
        for env, f in figures.final_bars(summ, metric, fig_dir, style, svg=svg).items():
            figs.append({"file": f, "env": env, "suite": suite_of[env], "caption": f"{env}: final {metric}"})
        for extra in extra_metrics(runs):
            e_curves = agg.learning_curves(table, extra)
            e_summary = agg.summary(agg.final_scores(table, extra))
            e_summary.to_csv(out / f"summary_{extra}.csv", index=False)
            curve_grid = panels.curve_grid(e_curves, extra, fig_dir, style, f"grid_curve_{extra}")
            grid(curve_grid, f"{extra}: every environment")
            grid(panels.final_grid(e_summary, extra, fig_dir, style, f"grid_final_{extra}"),
                 f"final {extra}: every environment")
            if e_summary["env"].nunique() > 1:
                figs.append({"file": figures.mean_over_envs_bars(e_summary, extra, fig_dir, style),
                             "caption": f"final {extra}, mean over environments"})
            if curve_grid:  # several environments: their grids show every panel (a report stays small)
                continue
            for env, f in figures.learning_curves(e_curves, extra, fig_dir, style, prefix=f"curve_{extra}").items():
                figs.append({"file": f, "env": env, "suite": suite_of[env], "caption": f"{env}: {extra}"})
            for env, f in figures.final_bars(e_summary, extra, fig_dir, style, prefix=f"final_{extra}").items():
                figs.append({"file": f, "env": env, "suite": suite_of[env], "caption": f"{env}: final {extra}"})
        for f, caption in panels.error_tracking(table, fig_dir, style):
            figs.append({"file": f, "caption": caption})
        for env, f in figures.per_task_bars(table, metric, fig_dir, style).items():
            figs.append({"file": f, "env": env, "suite": suite_of[env], "caption": f"{env}: final {metric} per task"})
        for env, f in figures.discor_diagnostics(train, fig_dir, style).items():
            figs.append({"file": f, "env": env, "suite": suite_of[env], "caption": f"{env}: DisCor temperature and ESS"})
        matrices = agg.score_matrices(final)
        if matrices:
            matrices = {style.label[k]: v for k, v in matrices.items()}
            point, interval, poi = agg.rliable_aggregates(matrices)
            n_runs, n_tasks = next(iter(matrices.values())).shape
            by_label = {style.label[c]: col for c, col in style.colour.items()}
            figs.append({"file": figures.aggregate_intervals(point, interval, n_runs, n_tasks, fig_dir, by_label),
                         "caption": "IQM and mean of min-max normalised final scores across tasks"})
            figs.append({"file": figures.performance_profiles(matrices, fig_dir, by_label),
                         "caption": "performance profiles"})
            if poi:
                figs.append({"file": figures.probability_of_improvement(poi, fig_dir),
                             "caption": "probability of improvement of DisCor"})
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
    diverged = [{"path": os.path.relpath(r.path, out),
                 "reason": "at step {step}: {quantity} not finite".format(**r.info.get("diverged", {"step": "?", "quantity": "?"}))}
                for r in runs if r.status == "diverged"]
    index = dashboard.write(out, rows, figs, listed, summary_md, title or f"discor_platform results: {out.name}",
                            partly_read=partly, diverged=diverged)
    if not quiet:
        also = f" ({len(partly)} partly read)" if partly else ""
        also += f" ({len(diverged)} diverged)" if diverged else ""
        print(f"discor_platform.report: {len(runs)} runs{also}, {len(skipped)} skipped -> {index}")
    return index


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python -m discor_platform.report", description=__doc__.split("\n\n")[0])
    p.add_argument("paths", nargs="+", type=Path, help="run directories or folders holding them")
    p.add_argument("--out", type=Path, default=Path("results") / "report", help="output folder (default results/report)")
    p.add_argument("--title")
    p.add_argument("--nontrivial", type=float, default=0.0,
                   help="multi-task envs: count tasks whose mean final value exceeds this (default 0: any success)")
    p.add_argument("--compress", action="store_true",
                   help="write the tidy table as evaluations/<env>.csv.gz (for a committed results record)")
    a = p.parse_args(argv)
    missing = [str(x) for x in a.paths if not x.exists()]
    if missing:
        print(f"discor_platform.report: error: no such path: {', '.join(missing)}", file=sys.stderr)
        return 2
    if a.out.exists() and not a.out.is_dir():
        print(f"discor_platform.report: error: --out {a.out} is a file, not a folder; pass a folder", file=sys.stderr)
        return 2
    report(a.paths, a.out, a.title, nontrivial=a.nontrivial, compress=a.compress)
    return 0


if __name__ == "__main__":
    sys.exit(main())
