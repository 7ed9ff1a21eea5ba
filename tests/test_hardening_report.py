"""The report on hostile inputs: one figure that fails costs only that figure, a 10^6-row
eval.csv is aggregated by the same numbers as the per-group route, and a long input says
what the report is doing."""
import numpy as np
import pandas as pd

from conftest import make_run
from discor_platform.analysis import report as report_cli
from discor_platform.analysis import aggregate as agg
from discor_platform.analysis import figures


def _per_group(table, metric):
    """The route the report took before: one bootstrap_ci per (env, config, step) group."""
    runs = agg.per_run_curve(table, metric)
    rows = []
    for (env, _, config, step), g in runs.groupby(["env", "config_id", "config", "step"]):
        lo, hi = agg.bootstrap_ci(g["value"].to_numpy())
        rows.append({"env": env, "config": config, "step": step, "mean": g["value"].mean(), "ci_low": lo,
                     "ci_high": hi, "n_seeds": g["seed"].nunique()})
    return pd.DataFrame(rows)


def test_learning_curves_equal_the_per_group_bootstrap_bit_for_bit():
    rng = np.random.default_rng(3)
    rows = []
    for env in ("b", "a"):
        # 9 and 130 seeds: numpy sums a 3-D array's last axis in another order from n = 8 on
        for config_id, config, n_seeds in (("x2", "c1", 3), ("x1", "c2", 1), ("x3", "c0", 5), ("x4", "c3", 9),
                                           ("x5", "c4", 130)):
            for seed in range(n_seeds):
                for step in range(0, 60, 10):
                    if rng.random() < 0.15:  # seeds that missed an evaluation: groups of other sizes
                        continue
                    for task in ("t1", "t2"):
                        rows.append({"env": env, "config": config, "config_id": config_id, "seed": seed,
                                     "step": step, "task": task, "return_mean": rng.normal()})
    table = pd.DataFrame(rows)
    table.loc[(table.seed == 1) & (table.step == 20), "return_mean"] = np.nan  # a run's value missing at a step
    expected, got = _per_group(table, "return_mean"), agg.learning_curves(table, "return_mean")
    assert expected["n_seeds"].nunique() > 4 and expected["n_seeds"].max() > 100 and expected["mean"].notna().all()
    pd.testing.assert_frame_equal(got, expected, check_exact=True)
    assert agg.learning_curves(table.iloc[:0], "return_mean").empty


def test_one_figure_that_fails_costs_that_figure_only(tmp_path, monkeypatch, capsys):
    for env in ("pendulum", "hopper"):
        for seed in (0, 1):
            make_run(tmp_path / "runs", env=env, seed=seed, values=(0.0, 1.0 + seed))
    real = figures.final_bars

    def fails_on_hopper(summary, *args, **kwargs):
        if (summary["env"] == "hopper").any():
            raise ValueError("Axis limits cannot be NaN or Inf")
        return real(summary, *args, **kwargs)

    monkeypatch.setattr(figures, "final_bars", fails_on_hopper)
    assert report_cli.main([str(tmp_path / "runs"), "--out", str(tmp_path / "report")]) == 0
    out = capsys.readouterr()
    assert "(1 figures not drawn)" in out.out
    assert "figure 'hopper: final return_mean' not drawn (ValueError: Axis limits cannot be NaN or Inf)" in out.err
    drawn = sorted(p.name for p in (tmp_path / "report" / "figures").glob("*.png"))
    assert {"final_pendulum.png", "curve_hopper.png", "curve_pendulum.png"} <= set(drawn)
    assert "final_hopper.png" not in drawn
    index = (tmp_path / "report" / "index.html").read_text()
    assert 'id="failed-figures"' in index and "hopper: final return_mean: ValueError" in index
    assert index.count('<tr class="run"') == 4
    assert (tmp_path / "report" / "summary.md").read_text().count("| hopper |") == 1


def test_a_long_input_says_what_the_report_is_doing(tmp_path, monkeypatch, capsys):
    make_run(tmp_path / "runs", seed=0, values=np.linspace(0, 1, 50))
    monkeypatch.setattr(report_cli, "LONG_INPUT_ROWS", 10)
    report_cli.main([str(tmp_path / "runs"), "--out", str(tmp_path / "report")])
    err = capsys.readouterr().err
    stages = [line for line in err.splitlines() if line.startswith("discor_platform.report: ")]
    assert stages == ["discor_platform.report: 50 evaluation rows from 1 runs: writing the tidy table ...",
                      "discor_platform.report: aggregating over seeds ...",
                      "discor_platform.report: drawing the figures ..."], err
