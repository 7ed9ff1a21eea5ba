"""The results pipeline on synthetic runs: statistics by hand, robustness, escaping, and the
end-to-end path sweep -> report -> dashboard."""
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from conftest import TINY, cli, make_run
from discor_platform.analysis import aggregate as agg
from discor_platform.analysis.collect import collect, tidy_eval
from discor_platform.analysis.report import report


def test_seed_statistics_by_hand(tmp_path):
    # final values over 10 seeds: nine 0s and one 10. Mean 1; the bootstrap mean is 10 k / 10
    # with k ~ Binomial(10, 0.1): P(k<=2) = 0.930 < 0.975 <= P(k<=3) = 0.987, so the 95% CI is [0, 3].
    for s in range(10):
        make_run(tmp_path, seed=s, values=(-5.0, 10.0 if s == 9 else 0.0), episodes=1 + s)
    runs, skipped = collect([tmp_path])
    assert len(runs) == 10 and not skipped
    table = tidy_eval(runs)
    s = agg.summary(agg.final_scores(table, "return_mean"))
    (row,) = s.itertuples()
    assert row.n_seeds == 10 and row.mean == pytest.approx(1.0)  # seeds, not episodes, are the unit
    assert (row.ci_low, row.ci_high) == (0.0, 3.0)
    # IQM = 25%-trimmed mean: 2 of 10 cut at each end -> mean of six 0s
    assert row.iqm == 0.0
    assert agg.iqm(np.arange(1.0, 9.0)) == pytest.approx(4.5)  # middle four of 1..8: 3,4,5,6
    assert agg.bootstrap_ci(np.array([2.0, 4.0])) == (2.0, 4.0)  # each extreme has probability 1/4
    curves = agg.learning_curves(table, "return_mean")
    assert curves[curves.step == 0]["mean"].item() == -5.0 and curves["n_seeds"].max() == 10


def test_configs_differing_beyond_the_seed_are_never_pooled(tmp_path):
    for s in range(3):
        make_run(tmp_path, seed=s, values=(0.0, 1.0), lr=3e-4)
        make_run(tmp_path, seed=s, values=(0.0, 5.0), lr=1e-3)
    s = agg.summary(agg.final_scores(tidy_eval(collect([tmp_path])[0]), "return_mean"))
    assert sorted(s["mean"]) == [1.0, 5.0] and set(s["n_seeds"]) == {3}
    assert all("algo.critic_lr" in c for c in s["config"])


def test_partial_corrupt_and_missing_runs(tmp_path):
    make_run(tmp_path, seed=0, values=(0.0, 1.0, 2.0))
    make_run(tmp_path, seed=1, values=(0.0, 3.0), status="running")  # killed or still running
    bad = make_run(tmp_path, seed=2)
    (bad / "run.json").write_text("{not json")
    empty = make_run(tmp_path, seed=3)
    (empty / "eval.csv").write_text("")
    runs, skipped = collect([tmp_path])
    assert sorted(int(r.label["seed"]) for r in runs) == [0, 1]
    assert sorted(str(s.path.name) for s in skipped) == ["seed2", "seed3"]
    assert any("JSONDecodeError" in s.reason for s in skipped) and any("eval.csv" in s.reason for s in skipped)
    index = report([tmp_path], tmp_path / "out", quiet=True)
    s = pd.read_csv(tmp_path / "out" / "summary.csv")
    assert s["partial_runs"].item() == 1 and s["mean"].item() == pytest.approx(2.5)  # last rows: 2 and 3
    page = index.read_text()
    assert "seed2" in page and "JSONDecodeError" in page


def test_every_run_string_is_escaped(tmp_path):
    evil = "<script>alert(1)</script>"
    make_run(tmp_path, env=evil, seed=0)
    page = report([tmp_path], tmp_path / "out", quiet=True).read_text()
    assert evil not in page and "&lt;script&gt;alert(1)&lt;/script&gt;" in page


def test_report_is_idempotent_and_aggregates_across_tasks(tmp_path):
    for env in ("a", "b"):
        for s in range(3):
            make_run(tmp_path, env=env, algo="sac", seed=s, values=(0.0, float(s)))
            make_run(tmp_path, env=env, algo="discor_sac", seed=s, values=(0.0, float(s) + 1.0))
    out = tmp_path / "out"
    report([tmp_path], out, quiet=True)
    first = sorted(p.name for p in (out / "figures").iterdir())
    assert {"aggregate_iqm_mean.png", "probability_of_improvement.png", "performance_profiles.png"} <= set(first)
    report([tmp_path], out, quiet=True)
    assert sorted(p.name for p in (out / "figures").iterdir()) == first
    md = (out / "summary.md").read_text()
    assert "| a | discor_sac | 3 | 2 [1, 3] |" in md


def test_sweep_ends_with_its_report(workdir):
    cli(["-m", "algo=sac,discor_sac", "seed=0,1"] + TINY + ["trainer.total_steps=200", "trainer.eval_every=100"],
        workdir)
    (index,) = Path(workdir, "results", "sweeps").glob("*/report/index.html")
    page = index.read_text()
    assert page.count('class="run"') == 4 and "discor_sac" in page
    assert (index.parent / "figures" / "curve_pendulum.png").is_file()
    table = pd.read_csv(index.parent / "evaluations.csv")
    assert set(table["seed"]) == {0, 1} and set(table["config"]) == {"sac", "discor_sac"}


def test_a_sweep_of_seed_groups_reports_every_seed(workdir):
    """seeds=K jobs in a sweep: the sweep's report has each seed's run, not one run per job."""
    cli(["-m", "algo=sac,discor_sac", "seeds=2"] + TINY + ["trainer.total_steps=200", "trainer.eval_every=100"],
        workdir)
    cli(["-m", "seeds=[4,5],[6,7]"] + TINY + ["trainer.total_steps=200", "trainer.eval_every=100"], workdir)
    first, second = sorted(Path(workdir, "results", "sweeps").glob("*/report/index.html"))
    for index, seeds, configs in ((first, {0, 1}, {"sac", "discor_sac"}), (second, {4, 5, 6, 7}, {"sac"})):
        table = pd.read_csv(index.parent / "evaluations.csv")
        assert set(table["seed"]) == seeds and set(table["config"]) == configs
        assert index.read_text().count('class="run"') == len(seeds) * len(configs)


def test_report_cli(workdir, tmp_path):
    make_run(tmp_path / "runs", seed=0)
    out = cli_report([str(tmp_path / "runs"), "--out", str(tmp_path / "rep")], workdir)
    assert "1 runs, 0 skipped" in out and (tmp_path / "rep" / "index.html").is_file()
    import subprocess
    import sys
    bad = subprocess.run([sys.executable, "-m", "discor_platform.report", "does/not/exist"], cwd=workdir,
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "no such path: does/not/exist" in bad.stderr


def cli_report(args, cwd):
    import subprocess
    import sys
    return subprocess.run([sys.executable, "-m", "discor_platform.report", *args], cwd=cwd, capture_output=True,
                          text=True, check=True).stdout


def test_multi_task_runs_get_per_task_bars_and_a_task_mean_curve(tmp_path):
    for s in range(2):
        d = make_run(tmp_path, env="mt2", algo="sac", seed=s, values=(0.0, 1.0), suite="metaworld")
        pd.DataFrame({"step": [0, 0, 10, 10], "task": ["reach", "push", "reach", "push"], "episodes": 3,
                      "return_mean": [0.0, 0.0, 4.0, 2.0 + s], "return_std": 0.0,
                      "success_rate": [0.0, 0.0, 1.0, 0.5]}).to_csv(d / "eval.csv", index=False)
    out = tmp_path / "out"
    report([tmp_path], out, quiet=True)
    assert (out / "figures" / "tasks_mt2.png").is_file()
    s = pd.read_csv(out / "summary.csv")
    # success rate is defined on every row: the metric; per run the mean over tasks: 0.75
    assert s["mean"].item() == pytest.approx(0.75)
    assert s["tasks"].item() == 2 and s["tasks_nontrivial"].item() == 2
    report([tmp_path], out, quiet=True, nontrivial=0.6)  # push's mean success 0.5 is below 0.6
    assert pd.read_csv(out / "summary.csv")["tasks_nontrivial"].item() == 1


def test_extra_eval_columns_are_plotted_without_special_cases(tmp_path):
    """The tabular suite writes normalized_return / value_error columns; the report plots
    them per environment (panel grids) and averages the final values over environments."""
    for env, base in (("grid", 0.5), ("chain", 0.9)):
        for algo, bonus in (("dqn", 0.0), ("discor_dqn", 0.1)):
            for s in range(2):
                d = make_run(tmp_path, env=env, algo=algo, seed=s, values=(0.0, 1.0), suite="tabular")
                ev = pd.read_csv(d / "eval.csv")
                ev["normalized_return"] = [0.0, base + bonus]
                ev["value_error"] = [3.0, 1.0 - bonus]
                ev.to_csv(d / "eval.csv", index=False)
    out = tmp_path / "out"
    report([tmp_path], out, quiet=True)
    names = {p.name for p in (out / "figures").iterdir()}
    # two environments: each extra column as one panel grid over them (curves and finals)
    assert {"grid_curve_value_error.png", "grid_final_normalized_return.png",
            "final_normalized_return_mean_over_envs.png"} <= names
    s = pd.read_csv(out / "summary_normalized_return.csv")
    assert s[(s.env == "grid") & (s.config == "discor_dqn")]["mean"].item() == pytest.approx(0.6)
    assert "value_error" in pd.read_csv(out / "evaluations.csv").columns


def test_rliable_intervals_are_the_same_every_time_whatever_numpy_global_rng_holds():
    """rliable draws bootstrap indices from numpy's global RNG; the report's figures must not
    depend on what ran before (the committed records regenerate byte for byte)."""
    rng = np.random.default_rng(0)
    m = {"discor_sac": rng.normal(size=(4, 3)), "sac": rng.normal(size=(4, 3))}
    first = agg.rliable_aggregates(m)
    np.random.seed(123)
    np.random.random(17)  # someone else's draws
    before = np.random.get_state()[1].copy()
    second = agg.rliable_aggregates(m)
    assert (np.random.get_state()[1] == before).all()  # the caller's global stream is left as it was
    assert first[2] is not None  # (point, interval) of the probability of improvement
    for a, b in zip([first[0], first[1], *first[2]], [second[0], second[1], *second[2]]):
        assert a.keys() == b.keys()
        for k in a:
            np.testing.assert_array_equal(a[k], b[k])
    assert "discor_sac,sac" in first[2][0]


def test_rliable_says_nothing_through_absl_logging(tmp_path):
    """A sweep's Hydra logging would print rliable's 'Calculating estimates for ...' as [HYDRA] lines:
    a report in a fresh process with logging at INFO, as a sweep's end has it, prints none."""
    import subprocess
    import sys

    for env in ("alpha", "beta"):
        for algo in ("sac", "discor_sac"):
            for s in range(3):
                make_run(tmp_path / "runs", env=env, algo=algo, seed=s, values=(0.0, 1.0 + s))
    code = f"""if True:
        import logging
        logging.basicConfig(level=logging.INFO, format="[HYDRA] %(message)s")
        from absl import logging as absl_logging
        before = absl_logging.get_verbosity()
        from discor_platform.analysis.report import report
        report([{str(tmp_path / "runs")!r}], {str(tmp_path / "out")!r}, quiet=True)
        print("verbosity kept", absl_logging.get_verbosity() == before)
    """
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "out" / "figures" / "aggregate_iqm_mean.png").is_file()  # rliable ran
    assert "Calculating estimates" not in proc.stderr + proc.stdout, proc.stderr[-2000:]
    assert "verbosity kept True" in proc.stdout  # absl's verbosity is left as it was


def test_one_seed_has_no_interval_and_says_so(tmp_path):
    make_run(tmp_path / "runs", seed=0, values=(0.0, 0.478))
    report([tmp_path / "runs"], tmp_path / "out", quiet=True)
    md = (tmp_path / "out" / "summary.md").read_text()
    assert "| 1 | 0.478 (n = 1, no interval) |" in md and "[0.478, 0.478]" not in md
