"""The tabular suite through the real CLI: exact and sampled mode in the generic trainer,
the presets end to end (with their report), exact resume, and bad input."""
import csv
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pandas as pd
import pytest
from hydra import compose, initialize_config_dir

from conftest import cli, run_dirs
from discor_platform.__main__ import config_dir
from discor_platform.config.schema import register
from discor_platform.config.validate import validate
from conftest import _assert_same_tree, _final, _reference_and_killed

register()
FAST = ["trainer.progress_bar=false", "threads=1"]
EXACT = ["mode=exact"] + FAST  # algo=fqi trainer=exact in one knob (test_mode_exact_is_fqi_with_the_exact_trainer)


def _rows(path: Path):
    with open(path) as f:
        return list(csv.DictReader(f))


def test_exact_mode_runs_in_the_generic_trainer(workdir):
    cli(["env=cliffwalk", "algo/weighting=discor", "trainer.total_steps=20"] + EXACT, workdir)
    (run,) = run_dirs(workdir)
    evals = _rows(run / "eval.csv")
    assert [int(r["step"]) for r in evals] == list(range(21))  # Q_0, then after every iteration
    for key in ("normalized_return", "normalized_return_smoothed", "value_error", "tq_qstar_diff_abs_mean"):
        assert key in evals[0]
    assert "corr_visitation_bellman_error" in evals[-1] and "corr_visitation_value_error_change" in evals[-1]
    train = _rows(run / "train.csv")
    assert len(train) == 20
    for key in ("project_loss", "fit_steps", "weight_entropy_normalized", "discor_tau1"):
        assert key in train[0]
    assert float(train[0]["weight_entropy_normalized"]) == pytest.approx(1.0)  # Delta_0 = 0: uniform
    assert all(11 <= float(r["fit_steps"]) <= 300 for r in train)


@pytest.mark.parametrize("weighting", ["uniform", "onpolicy", "discor_oracle"])
def test_exact_weight_statistics_are_those_of_the_weights_used(workdir, weighting):
    """train.csv's weight statistics describe the distribution over the table: exactly those of
    equal weights for Unif(s, a), far from them for d^pi (cliffwalk's near-greedy policy visits
    one path) and the oracle's (Q_0's error is larger on some (s, a) than on others; from tau_0 = 0.1,
    where the paper's tau_0 = 10 keeps its first weights near uniform)."""
    sharp = ["algo.weighting.tau_init=0.1"] if weighting == "discor_oracle" else []
    cli(["env=cliffwalk", f"algo/weighting={weighting}", "trainer.total_steps=3"] + sharp + EXACT, workdir)
    (run,) = run_dirs(workdir)
    ess = [float(r["weight_ess"]) for r in _rows(run / "train.csv")]
    assert len(ess) == 3
    if weighting == "uniform":
        assert ess == [1.0, 1.0, 1.0]
    else:
        assert all(e < 0.9 for e in ess), ess


def test_exact_run_killed_at_a_random_point_resumes_exactly(tmp_path):
    args = ["env=grid16randomobs", "algo/weighting=replay", "trainer.total_steps=80",
            "trainer.checkpoint_every=7", "seed=4"] + EXACT
    ref, run = _reference_and_killed(tmp_path, args, max_delay=2.0)
    state, ref_state = _final(run)[1], _final(ref)[1]
    for key in ("agent", "weighting", "evaluator"):
        _assert_same_tree(state[key], ref_state[key], key)


def test_sampled_mode_with_a_model_based_distribution_resumes_exactly(tmp_path):
    args = ["env=cliffwalk", "algo=dqn", "algo/weighting=onpolicy", "algo.target_update_period=50",
            "trainer.total_steps=640", "trainer.checkpoint_every=32", "trainer.updates_per_step=1", "seed=2"] + FAST
    ref, run = _reference_and_killed(tmp_path, args, max_delay=2.0)
    state, ref_state = _final(run)[1], _final(ref)[1]
    for key in ("agent", "weighting", "replay"):
        _assert_same_tree(state[key], ref_state[key], key)
    evals = _rows(ref / "eval.csv")
    assert len(evals) == 641 // 32 + 1 and "value_error" in evals[0]


def _preset(name):
    with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
        cfg = compose("config", overrides=[f"experiment={name}"], return_hydra_config=True)
        params = {k: str(v).split(",") for k, v in cfg.hydra.sweeper.params.items()}
        # every value of every swept key composes and validates (one at a time)
        for key, values in params.items():
            for value in values:
                validate(compose("config", overrides=[f"experiment={name}", f"{key}={value}"]))
    return params


def test_tabular_presets_cover_the_paper_comparison():
    exact, sampled = _preset("tabular_exact"), _preset("tabular_sampled")
    for params in (exact, sampled):
        assert len(params["env"]) == 8 and len(params["seed"]) >= 4
        assert params["algo.alpha"] == ["0.01", "0.1"]
        assert len(params["algo/weighting"]) == 6
    assert set(exact["algo/weighting"]) == {"onpolicy", "replay", "uniform", "per", "discor", "discor_oracle"}
    motivation = _preset("tabular_motivation")
    assert set(motivation["algo/weighting"]) == {"onpolicy", "replay", "uniform"}
    assert set(motivation["algo.network"]) == {"mlp", "tabular"}


PRESET_RUNS = {
    "tabular_exact": ["env=sparsegraph", "seed=0", "algo.alpha=0.1", "trainer.total_steps=2",
                      "algo.max_project_steps=20"],
    "tabular_motivation": ["seed=1", "trainer.total_steps=2", "algo.max_project_steps=20"],
    "tabular_sampled": ["env=cliffwalk", "seed=0", "algo.alpha=0.1", "trainer.total_steps=64",
                        "trainer.updates_per_step=0.5"],
}


@pytest.fixture(scope="module")
def preset_runs(tmp_path_factory):
    """Each whole preset, narrowed on the command line to one value of some swept keys; two
    at a time (the presets run with one thread)."""
    def one(preset):
        cwd = tmp_path_factory.mktemp(preset)
        cli([f"experiment={preset}"] + PRESET_RUNS[preset], cwd, timeout=600)
        return preset, cwd

    with ThreadPoolExecutor(2) as pool:
        return dict(pool.map(one, PRESET_RUNS))


@pytest.mark.parametrize("preset", sorted(PRESET_RUNS))
def test_tabular_preset_runs_end_to_end_with_its_report(preset_runs, preset):
    workdir = preset_runs[preset]
    runs = run_dirs(workdir)
    assert len(runs) == 6
    assert all(_rows(r / "eval.csv")[-1]["value_error"] for r in runs)
    (index,) = Path(workdir, "results", "sweeps").glob("*/report/index.html")
    assert index.read_text().count('class="run"') == 6
    table = pd.read_csv(index.parent / "evaluations.csv")
    assert "normalized_return" in table.columns or "normalized_return" in set(table.get("metric", []))


BAD = [
    (["env=cartpole", "algo=dqn", "algo/weighting=discor_oracle"],
     "algo/weighting=discor_oracle needs the exact model of a tabular MDP"),
    (["env=grid16randomobs"], "the tabular MDPs have discrete actions"),
    (["env=grid16randomobs", "algo=fqi"], "exact mode is mode=exact (algo=fqi with trainer=exact, both), but this "
                                          "run has algo=fqi with trainer.source=online"),
    (["env=grid16randomobs", "mode=exact", "algo=dqn"], "but this run has algo=dqn with trainer.source=exact"),
    (["env=grid16randomobs", "mode=exact", "experiment=tabular_sampled"], "this run has algo=dqn with trainer.source"),
    (["env=cartpole", "mode=exact"], "exact mode (mode=exact, or algo=fqi with trainer=exact) needs an exact model, "
                                     "but env=cartpole is not a tabular MDP"),
    (["env=cartpole", "algo=fqi", "trainer=exact"], "needs an exact model, but env=cartpole"),
    (["env=cartpole", "algo=dqn", "trainer=exact"], "needs an exact model, but env=cartpole"),
    (["env=grid16randomobs", "algo=dqn", "algo/weighting=replay"], "exact mode only"),
    (["env=grid16randomobs", "algo=fqi", "trainer=exact", "algo/weighting=uniform_sa"], "sampled mode only"),
    (["env=grid16randomobs", "algo=fqi", "trainer=exact", "algo.network=lookup"], "valid choices: mlp, tabular"),
    (["env=tree", "algo=fqi", "trainer=exact", "env.depth=40"], "env.depth must be in [1, 16]"),
]


@pytest.mark.parametrize("args,message", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_tabular_input_is_refused_before_any_compute(workdir, args, message):
    proc = cli(args, workdir, check=False)
    assert proc.returncode == 2, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("discor_platform: error: "), proc.stderr
    assert message in lines[0]
    assert not Path(workdir, "results").exists()


@pytest.mark.parametrize("extra", [["algo/weighting=discor"], ["experiment=smoke", "algo/weighting=replay"],
                                   ["env=tree", "algo/weighting=discor_oracle", "algo.network=tabular"]])
def test_mode_exact_is_fqi_with_the_exact_trainer(extra):
    """One knob, the same config and the same run directory (so a run made with one spelling
    resumes with the other) as the two choices it makes."""
    from omegaconf import OmegaConf

    from discor_platform.rundir import run_dir_name

    with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
        one, two = (compose("config", overrides=["env=cliffwalk"] + choice + extra, return_hydra_config=True)
                    for choice in (["mode=exact"], ["algo=fqi", "trainer=exact"]))
    assert one.algo.name == "fqi" and one.trainer.source == "exact"
    jobs = [{k: v for k, v in OmegaConf.to_container(c).items() if k != "hydra"} for c in (one, two)]
    assert jobs[0] == jobs[1]
    dirs = [run_dir_name(c.hydra.runtime.choices, c.hydra.overrides.task, 0) for c in (one, two)]
    assert dirs[0] == dirs[1] and "/fqi-" in dirs[0], dirs
