"""Learning checks with budgets and thresholds measured over 10 seeds on this 2-core CPU
(the runs go two at a time with one torch thread each).

- SAC on Pendulum, the quickstart preset (6000 env steps, 128x128, evaluations of 5
  episodes every 1000 steps): the mean of the last two evaluations (steps 5000 and 6000;
  one 5-episode evaluation can dip, see DisCor's seed 9 and fused seed 7 below) for seeds
  0-9: -198, -233, -125, -179, -199, -98, -193, -175, -148, -276 (10 of 10 above the -400
  threshold; a random policy scores about -1200 to -1500). Final evaluations alone: -169,
  -217, -124, -175, -202, -97, -123, -172, -122, -194.
- DisCor-SAC on Pendulum, the same budget and threshold on the final evaluation alone:
  seeds 0-9 ended at -169, -216, -350, -172, -205, -97, -98, -173, -370, -778 (9 of 10;
  seed 9 had reached -431 at step 5000 and dipped: 5-episode evaluations are noisy).
- SAC seeds trained together in pairs (seeds=2, precision=bf16; pairs 0-1 .. 8-9), the
  same budget, criterion and threshold: -251, -233, -125, -180, -201, -98, -303, -306, -148,
  -197 (10 of 10). Final evaluations alone: -170, -217, -124, -176, -198, -97, -123, -433,
  -122, -195 (seed 7 was at -178 at step 5000, as its single run, and dipped).
- SAC on Pendulum as a user gets it, `env=pendulum algo=sac` (the paper's SAC defaults: [256,
  256], 5000 random warm-up steps) cut to 10k env steps, evaluations of 10 episodes every 1000:
  the mean of the evaluations at steps 9000 and 10000 for seeds 0-9 (trained as seeds=5 twice):
  -180, -180, -136, -151, -177, -137, -141, -192, -133, -199 (10 of 10 above -400; they learn
  between steps 7000 and 8000). Seed 1 is the test's run.
- DQN on CartPole as a user gets it, `env=cartpole algo=dqn` (rl-baselines3-zoo's tuned
  settings, conf/protocol/env_algo/cartpole_dqn.yaml: 50k env steps, evaluations of 10 episodes): the best
  evaluation at steps 35k-50k (DQN oscillates on CartPole, so one evaluation is a poor summary;
  the zoo's recipe solves it, 500, for most seeds by then) for seeds 0-9 (trained as seeds=5
  twice, evaluated every 2500 steps, read at the default's 5000): 428, 232, 500, 500, 500, 500,
  500, 500, 466, 500 (10 of 10 above the threshold 200; a random policy scores about 22, a
  constant one 9). Seed 5 is the single run, seeds 7 and 8 the pair trained together.
"""
import csv
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from conftest import cli, run_dirs

DQN_CARTPOLE = ["env=cartpole", "algo=dqn"]  # the defaults a user gets, budget included


RUNS = {
    "sac": ["experiment=quickstart", "algo=sac", "seed=3"],
    "discor_sac": ["experiment=quickstart", "algo=discor_sac", "seed=4"],
    "sac_plain": ["env=pendulum", "algo=sac", "trainer.total_steps=10000", "trainer.eval_every=1000", "seed=1"],
    "dqn": DQN_CARTPOLE + ["seed=5"],
    # two seeds trained together (fused networks) in bf16: each must learn as a single run does
    "sac_seeds": ["experiment=quickstart", "algo=sac", "seed=6", "seeds=2", "precision=bf16"],
    "dqn_seeds": DQN_CARTPOLE + ["seed=7", "seeds=2"],  # likewise for DQN, fp32
}


def _rows(run_dir):
    with open(run_dir / "eval.csv") as f:
        return [(int(r["step"]), float(r["return_mean"])) for r in csv.DictReader(f)]


def _eval(workdir, args):
    cli(args + ["trainer.progress_bar=false", "threads=1"], workdir, timeout=900)
    rows = [_rows(run_dir) for run_dir in run_dirs(workdir)]
    return rows if any(a.startswith("seeds=") for a in args) else rows[0]


@pytest.fixture(scope="module")
def curves(tmp_path_factory):
    """The runs, two at a time with one thread each (the 2 cores, no oversubscription)."""
    def one(name):
        return name, _eval(tmp_path_factory.mktemp(name), RUNS[name])

    with ThreadPoolExecutor(2) as pool:  # the longest first
        return dict(pool.map(one, ["dqn_seeds", "dqn", "discor_sac", "sac_seeds", "sac_plain", "sac"]))


def _late_pendulum_return(rows) -> float:
    """The mean of the evaluations at steps 5000 and 6000 (the docstring's criterion)."""
    assert [step for step, _ in rows[-2:]] == [5000, 6000], rows
    return float(np.mean([ret for _, ret in rows[-2:]]))


def test_sac_learns_pendulum(curves):
    rows = curves["sac"]
    assert _late_pendulum_return(rows) > -400.0, f"evaluation returns {[round(r) for _, r in rows]}"


def test_sac_learns_pendulum_with_the_defaults_a_user_gets(curves):
    rows = curves["sac_plain"]
    late = [ret for step, ret in rows if step >= 9000]
    assert [step for step, _ in rows if step >= 9000] == [9000, 10000], rows
    assert np.mean(late) > -400.0, f"evaluation returns {[round(r) for _, r in rows]}"


def test_discor_sac_learns_pendulum(curves):
    rows = curves["discor_sac"]
    assert rows[-1][1] > -400.0, f"final evaluation return {rows[-1][1]:.1f} (first {rows[0][1]:.1f})"


def test_sac_seeds_trained_together_each_learn_pendulum(curves):
    """Seeds 6 and 7 trained together with bf16 hidden layers, by the single run's criterion
    (their single runs: -193 and -175; this pair: -303 and -306 when measured)."""
    assert len(curves["sac_seeds"]) == 2
    for rows in curves["sac_seeds"]:
        assert _late_pendulum_return(rows) > -400.0, f"evaluation returns {[round(r) for _, r in rows]}"


def _best_late_cartpole_return(rows) -> float:
    """The best evaluation at steps 35k-50k (the docstring's criterion)."""
    late = [ret for step, ret in rows if step >= 35_000]
    assert [step for step, _ in rows if step >= 35_000] == [35_000, 40_000, 45_000, 50_000], rows
    return max(late)


def test_dqn_learns_cartpole(curves):
    rows = curves["dqn"]
    assert _best_late_cartpole_return(rows) > 200.0, f"evaluation returns {[round(r) for _, r in rows]}"


def test_dqn_seeds_trained_together_each_learn_cartpole(curves):
    assert len(curves["dqn_seeds"]) == 2
    for rows in curves["dqn_seeds"]:
        assert _best_late_cartpole_return(rows) > 200.0, f"evaluation returns {[round(r) for _, r in rows]}"
