"""Tabular FQI run over iterations (agents/fqi.py with weighting/exact.py): convergence to Q*,
the projection's stopping rules, exact evaluation, and the iteration counts of the distributions."""
import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from conftest import FixedAgent
from discor_platform.agents.fqi import FQI
from discor_platform.config.schema import FQIConfig
from discor_platform.envs.tabular import TabularEnv
from discor_platform.evaluation.tabular import TabularEvaluator
from discor_platform.tabular import build_mdp
from test_tabular_fqi import _weighting


def _fqi(mdp, **kw):
    cfg = OmegaConf.structured(FQIConfig)
    for k, v in kw.items():
        cfg[k] = v
    torch.manual_seed(0)
    return FQI(cfg, None, torch.device("cpu"), mdp)


def _iterate(agent, weighting):
    """One FQI iteration as exact_fqi.py runs it."""
    target = agent.targets()
    info, _ = agent.fit(target, weighting.distribution(target), weighting.refit)
    weighting.observe(info)
    return info


def _run(agent, weighting, mdp, iterations):
    return [_iterate(agent, weighting) for _ in range(iterations)]


def test_tabular_fqi_converges_to_q_star():
    """The one-hot ('tabular') network with exact backups is value iteration up to the fit."""
    mdp = build_mdp("cliffwalk")
    agent = _fqi(mdp, network="tabular")
    _run(agent, _weighting("uniform", agent, mdp), mdp, 300)
    q_star = mdp.q_star(0.95, 0.01)
    assert np.abs(agent.q_table() - q_star).max() < 0.05 * np.abs(q_star).max()


def test_projection_stopping_and_the_rtol_latch():
    mdp = build_mdp("cliffwalk")
    for legacy in (True, False):
        agent = _fqi(mdp, network="tabular", legacy_rtol_latch=legacy)
        assert not agent._stop(9, 0.0, 0.0)                 # never before min_project_steps
        assert agent._stop(10, 5e-9, 1.0)                    # atol
        assert not agent.rtol_latched                        # atol does not latch
        assert not agent._stop(10, 0.5, 1.0)                 # a real change
        assert agent._stop(10, 1.0, 1.0 + 1e-6)              # relative change <= 1e-5
        assert agent.rtol_latched
        # Fu et al.'s RtolStop never resets: every later fit stops at its first check.
        assert agent._stop(10, 0.5, 1.0) is legacy
    # Through update(): once latched, a fit takes exactly min_project_steps + 1 = 11 steps.
    agent = _fqi(mdp, network="tabular")
    agent.rtol_latched = True
    assert [int(i["fit_steps"]) for i in _run(agent, _weighting("uniform", agent, mdp), mdp, 3)] == [11, 11, 11]
    agent = _fqi(mdp, network="tabular", atol=0.0, rtol=0.0)
    assert [int(i["fit_steps"]) for i in _run(agent, _weighting("uniform", agent, mdp), mdp, 2)] == [300, 300]


def test_subnormals_are_flushed_inside_the_projection_only():
    """The fit flushes subnormals (for speed) and leaves IEEE arithmetic to everything else,
    whose Q-function it returns the same: 60 iterations of cliffwalk with and without."""
    tiny = torch.tensor([1e-39])  # a float32 subnormal
    mdp = build_mdp("cliffwalk")
    tables = []
    for flush in (True, False):
        agent = _fqi(mdp)
        agent.flush_subnormals = flush
        _run(agent, _weighting("uniform", agent, mdp), mdp, 60)
        assert (tiny * 1.0).item() > 0  # restored after every fit
        tables.append(agent.q_table())
    assert np.array_equal(tables[0], tables[1])


def test_exact_evaluation_of_q_star_is_normalised_to_one():
    mdp = build_mdp("grid16randomsparse")
    ev = TabularEvaluator(mdp, "g", 0.95, 0.01, legacy_rollouts=True)
    row = ev.evaluate(FixedAgent(mdp.q_star(0.95, 0.01), 0.95, 0.01), step=1)[0]
    assert row["return_mean"] == pytest.approx(34.000, abs=5e-4)
    assert row["normalized_return"] == pytest.approx(1.0)
    assert row["value_error"] == pytest.approx(0.0, abs=1e-9)
    assert row["normalized_return_smoothed"] == pytest.approx(1 / 50)  # the zero-padded window
    zero = ev.evaluate(FixedAgent(np.zeros((256, 5)), 0.95, 0.01), step=2)[0]
    assert zero["normalized_return"] == pytest.approx(0.0, abs=1e-9)
    assert zero["value_error"] > 1.0 and "corr_visitation_bellman_error" in zero


def _stable_solve_iteration(returns, threshold=0.9):
    """The first iteration after which the normalised return stays >= threshold (inf: never)."""
    k = len(returns)
    while k > 0 and returns[k - 1] >= threshold:
        k -= 1
    return k + 1 if k < len(returns) else float("inf")


def test_tree_on_policy_needs_many_more_iterations_than_the_oracle():
    """Theorem 2.1 / D.3, qualitatively (4 seeds): on the depth-5 tree with aliased features, on-policy
    FQI lacks corrective feedback; DisCor (oracle) solves it in a few iterations. The oracle here
    takes tau from the error's own scale (tau_rule=mean_exponent), the sharp distribution the
    theorem's argument is about; with the paper's practical tau (tau_0 = 10, moving average) the
    weights stay near uniform and one seed of 4 is unsolved in 60 iterations ([6, 6, 6, inf]).
    Measured (iterations until the normalised return stays >= 0.9) on AMD EPYC (avx512_bf16):
    on-policy [20, inf, 7, 20], oracle [6, 40, 6, 6]; on Intel (AMX): [inf, inf, 7, 57], [6, 40, 6, 7]."""
    mdp = build_mdp("tree", 5)
    solve = {}
    for name in ("onpolicy", "discor_oracle"):
        solve[name] = []
        for seed in range(4):
            torch.manual_seed(seed)
            agent = FQI(OmegaConf.structured(FQIConfig), None, torch.device("cpu"), mdp)
            ev = TabularEvaluator(mdp, "tree", 0.95, 0.01, True)
            w = _weighting(name, agent, mdp, **({"tau_rule": "mean_exponent"} if name == "discor_oracle" else {}))
            returns = []
            for k in range(1, 61):
                _iterate(agent, w)
                returns.append(ev.evaluate(agent, k)[0]["normalized_return"])
            solve[name].append(_stable_solve_iteration(returns))
    oracle, onpolicy = np.median(solve["discor_oracle"]), np.median(solve["onpolicy"])
    assert max(solve["discor_oracle"]) < 50, solve
    assert onpolicy >= 3 * oracle, solve


def test_monte_carlo_evaluation_agrees_with_the_exact_return():

    mdp = build_mdp("grid16randomobs")
    q_star = mdp.q_star(0.95, 0.1)
    exact = TabularEvaluator(mdp, "g", 0.95, 0.1, legacy_rollouts=True)
    mc = TabularEvaluator(mdp, "g", 0.95, 0.1, legacy_rollouts=True, mc_episodes=300,
                          make_env=lambda: TabularEnv(mdp, legacy_rollouts=True))
    agent = FixedAgent(q_star, 0.95, 0.1)
    want = exact.evaluate(agent, 1)[0]["return_mean"]
    row = mc.evaluate(agent, 1)[0]
    assert want == pytest.approx(40.848, abs=5e-4) and row["episodes"] == 300
    assert row["return_mean"] == pytest.approx(want, abs=4 * row["return_std"] / np.sqrt(300) + 1e-6)
