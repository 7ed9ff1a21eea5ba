"""Exact operators, distributions and FQI against hand computation, brute-force loops and
Monte-Carlo estimates (independent routes, not the code's own output)."""
import numpy as np
import pytest
import torch
from omegaconf import OmegaConf
from scipy.special import logsumexp

from discor_platform.config.schema import WEIGHTING_SCHEMAS
from discor_platform.envs.tabular import TabularEnv
from discor_platform.tabular import build_mdp
from discor_platform.tabular.mdp import backup, boltzmann, visitation
from discor_platform.weighting.exact import make_exact_weighting

from conftest import FixedAgent, chain_mdp


def _weighting(name, agent, mdp, **kw):
    cfg = OmegaConf.structured(WEIGHTING_SCHEMAS[name])
    for k, v in kw.items():
        cfg[k] = v
    return make_exact_weighting(cfg, agent, mdp, "cpu")


def test_exact_backup_matches_a_brute_force_loop():
    mdp = build_mdp("grid16randomobs")
    P = mdp.dense_P()
    rng = np.random.default_rng(0)
    Q = rng.normal(size=(256, 5))
    gamma, alpha = 0.95, 0.1
    expected = np.empty_like(Q)
    for s in range(256):
        for a in range(5):
            total = 0.0
            for s2 in range(256):
                if P[s, a, s2]:
                    total += P[s, a, s2] * alpha * np.log(np.sum(np.exp(Q[s2] / alpha)))
            expected[s, a] = mdp.R[s, a] + gamma * total
    np.testing.assert_allclose(backup(mdp, Q, gamma, alpha), expected, rtol=1e-10)
    # alpha = 0: the hard max
    hard = mdp.R + gamma * np.einsum("sap,p->sa", P, Q.max(1))
    np.testing.assert_allclose(backup(mdp, Q, gamma, 0.0), hard, rtol=1e-10)


def test_visitation_matches_monte_carlo():
    mdp = build_mdp("grid16randomobs")
    rng = np.random.default_rng(1)
    pi = boltzmann(rng.normal(size=(256, 5)), 0.5)
    env = TabularEnv(mdp, legacy_rollouts=False)  # the noisy P, as d^pi uses
    counts = np.zeros((256, 5))
    episodes = 1500
    for ep in range(episodes):
        _, info = env.reset(seed=ep)
        s = info["state"]
        for _ in range(mdp.horizon):
            a = rng.choice(5, p=pi[s])
            counts[s, a] += 1
            _, _, _, _, info = env.step(a)
            s = info["state"]
    mc = counts / counts.sum()
    d = visitation(mdp, pi)
    assert d.sum() == pytest.approx(1.0)
    assert np.abs(mc - d).max() < 0.006
    assert np.abs(mc - d).sum() < 0.12


def test_discor_delta_recursion_by_hand():
    """Algorithm 1's recursion, with the earlier tabular temperature (tau_rule=mean_exponent:
    tau = the mean of the exponent's argument)."""
    mdp = chain_mdp()
    gamma = 0.5
    agent = FixedAgent([[0, 0], [0, 0], [0, 0]], gamma, 0.0)
    w = _weighting("discor", agent, mdp, tau_rule="mean_exponent")
    # k = 0: Delta_0 = 0 -> uniform weights
    np.testing.assert_allclose(w.distribution(None).numpy(), np.full(6, 1 / 6), rtol=1e-6)
    Q1 = np.array([[0, 1], [2, 0], [0, 3]], float)
    Y0 = np.array([[0.5, 1], [1, 0], [0, 1]], float)            # T Q_0 (any values: the fit's targets)
    w.observe({"q": torch.tensor(Q1.ravel())[None], "target": torch.tensor(Y0.ravel())})
    np.testing.assert_allclose(w.delta, [[0.5, 0], [1, 0], [0, 2]])   # Delta_1 = |Q_1 - T Q_0|
    agent.Q = Q1  # greedy pi_1: s0 -> right, s1 -> stay, s2 -> right
    # sum_a' pi_1(a'|s') Delta_1(s', a') = [0, 1, 2]; P of it: [[0, 1], [1, 2], [2, 2]]; times gamma:
    next_error = np.array([[0, 0.5], [0.5, 1], [1, 1]])
    tau = next_error.mean() + 1e-6
    expected = np.exp(-next_error / tau)
    np.testing.assert_allclose(w.distribution(None).numpy(), (expected / expected.sum()).ravel(), rtol=1e-5)
    assert w.tau == pytest.approx(4 / 6, abs=1e-5)
    # Delta_2 = |Q_2 - T Q_1| + gamma P^{pi_1} Delta_1, here with a perfect fit:
    w.observe({"q": torch.tensor(Q1.ravel())[None], "target": torch.tensor(Q1.ravel())})
    np.testing.assert_allclose(w.delta, next_error)


@pytest.mark.parametrize("name", ["discor", "discor_oracle"])
def test_tabular_discor_temperature_defaults_to_the_papers_rule(name):
    """App. H.2 / Algorithm 3 line 11, for all experiments: tau_0 = 10, then
    tau <- (1 - eta) tau + eta mean(Delta), eta = 0.005 (one FQI iteration, one update)."""
    cfg = OmegaConf.structured(WEIGHTING_SCHEMAS[name])
    assert (cfg.tau_init, cfg.tau_rate, cfg.tau_rule, cfg.fixed_tau) == (10.0, 0.005, "moving_average", False)


def test_exact_discor_moving_average_temperature_by_hand():
    """The chain of the test above, tau_0 = 10, eta = 0.1. k = 0: Delta_0 = 0, uniform weights at
    tau 10, then tau_1 = 0.9 * 10 + 0.1 * 0 = 9. Delta_1 = [[0.5, 0], [1, 0], [0, 2]] (mean 3.5/6).
    k = 1: the weights exp(-x / 9) with x = gamma P^{pi_1} Delta_1, then
    tau_2 = 0.9 * 9 + 0.1 * 3.5/6 = 8.158333."""
    mdp, gamma = chain_mdp(), 0.5
    agent = FixedAgent([[0, 0], [0, 0], [0, 0]], gamma, 0.0)
    w = _weighting("discor", agent, mdp, tau_rate=0.1)
    np.testing.assert_allclose(w.distribution(None).numpy(), np.full(6, 1 / 6), rtol=1e-6)
    Q1 = np.array([[0, 1], [2, 0], [0, 3]], float)
    Y0 = np.array([[0.5, 1], [1, 0], [0, 1]], float)
    logged = w.observe({"q": torch.tensor(Q1.ravel())[None], "target": torch.tensor(Y0.ravel())})
    assert float(logged["discor_tau1"]) == pytest.approx(10.0)   # the tau the weights used
    assert w.tau == pytest.approx(9.0)                            # the next one
    agent.Q = Q1
    next_error = np.array([[0, 0.5], [0.5, 1], [1, 1]])
    expected = np.exp(-next_error / 9.0)
    np.testing.assert_allclose(w.distribution(None).numpy(), (expected / expected.sum()).ravel(), rtol=1e-5)
    logged = w.observe({"q": torch.tensor(Q1.ravel())[None], "target": torch.tensor(Q1.ravel())})
    assert float(logged["discor_tau1"]) == pytest.approx(9.0)
    assert w.tau == pytest.approx(0.9 * 9 + 0.1 * 3.5 / 6)
    # the temperature is part of the checkpoint: a restored weighting goes on from tau_2
    restored = _weighting("discor", agent, mdp, tau_rate=0.1)
    restored.load_state_dict(w.state_dict())
    assert restored.tau == w.tau
    # fixed_tau keeps tau_0 whatever Delta does
    fixed = _weighting("discor", agent, mdp, fixed_tau=True, tau_init=2.0)
    fixed.distribution(None)
    fixed.observe({"q": torch.tensor(Q1.ravel())[None], "target": torch.tensor(Y0.ravel())})
    assert fixed.tau == 2.0


def test_exact_oracle_moving_average_tracks_the_mean_true_error():
    """The oracle's tau moves towards E_b |Q_k - Q*| (here Unif(s, a)), the error it weights by."""
    mdp = build_mdp("cliffwalk")
    Q = np.random.default_rng(5).normal(size=(26, 2))
    agent = FixedAgent(Q, 0.95, 0.1)
    w = _weighting("discor_oracle", agent, mdp, tau_rate=0.5)
    w.distribution(None)
    w.observe({})
    true_mean = np.abs(Q - mdp.q_star(0.95, 0.1)).mean()
    assert w.tau == pytest.approx(0.5 * 10 + 0.5 * true_mean)


def test_discor_started_from_the_true_initial_error_by_hand():
    """delta_init=true_error: Delta_0 = |Q_0 - Q*| (Q* of the chain with gamma 0.5 by hand:
    V*(2) = 1 + V*(2) / 2 = 2, so Q* = [[0.25, 0.5], [0.5, 1], [1, 2]]); then Algorithm 1's recursion."""
    mdp, gamma = chain_mdp(), 0.5
    Q0 = np.array([[0, 1], [1, 0], [0, 1]], float)              # greedy pi_0: right, stay, right
    agent = FixedAgent(Q0, gamma, 0.0)
    w = _weighting("discor", agent, mdp, delta_init="true_error", tau_rule="mean_exponent")
    np.testing.assert_allclose(w.delta, [[0.25, 0.5], [0.5, 1], [1, 1]], atol=1e-7)
    # sum_a' pi_0 Delta_0(s', a') = [0.5, 0.5, 1]; P of it: [[0.5, 0.5], [0.5, 1], [1, 1]]; times gamma:
    next_error = np.array([[0.25, 0.25], [0.25, 0.5], [0.5, 0.5]])
    expected = np.exp(-next_error / (next_error.mean() + 1e-6))
    np.testing.assert_allclose(w.distribution(None).numpy(), (expected / expected.sum()).ravel(), rtol=1e-5)
    assert w.tau == pytest.approx(0.375, abs=1e-5)
    # Delta_1 = |Q_1 - T Q_0| + gamma P^{pi_0} Delta_0, with a fit that is off by 1 at (0, 0) only:
    target = Q0.ravel().copy()
    fit = target.copy()
    fit[0] += 1.0
    w.observe({"q": torch.tensor(fit)[None], "target": torch.tensor(target)})
    np.testing.assert_allclose(w.delta, next_error + np.array([[1, 0], [0, 0], [0, 0]]), atol=1e-7)
    # the default (Algorithm 1) starts from zero; the oracle ignores the option
    assert not _weighting("discor", agent, mdp).delta.any()


def test_discor_started_from_the_reward_bound_by_hand():
    """delta_init=reward_bound: Delta_0 = max(hi - Q_0, Q_0 - lo) with Q*(s, a) bounded by
    R(s, a) + gamma [R_min, R_max + alpha log A] / (1 - gamma). The chain, gamma 0.5, alpha 0:
    lo = R, hi = R + 1; at (2, 1) R = 1, so [1, 2] (Q* = 2 there, by hand above)."""
    mdp, gamma = chain_mdp(), 0.5
    Q0 = np.array([[0, 1], [1, 0], [0, 3]], float)
    w = _weighting("discor", FixedAgent(Q0, gamma, 0.0), mdp, delta_init="reward_bound")
    # hi - Q0 = [[1, 0], [0, 1], [1, -1]]; Q0 - lo = [[0, 1], [1, 0], [0, 2]]
    np.testing.assert_allclose(w.delta, [[1, 1], [1, 1], [1, 2]])
    # alpha = 0.2 widens hi by gamma alpha log 2 / (1 - gamma) = 0.2 log 2
    w = _weighting("discor", FixedAgent(Q0, gamma, 0.2), mdp, delta_init="reward_bound")
    np.testing.assert_allclose(w.delta[0, 0], 1 + 0.2 * np.log(2))


@pytest.mark.parametrize("name,alpha", [("cliffwalk", 0.01), ("grid16randomsparse", 0.1), ("mountaincar", 0.1)])
def test_the_reward_bound_is_above_the_true_initial_error(name, alpha):
    mdp = build_mdp(name)
    Q0 = np.random.default_rng(3).normal(scale=3.0, size=(mdp.n_states, mdp.n_actions))
    agent = FixedAgent(Q0, 0.95, alpha)
    bound = _weighting("discor", agent, mdp, delta_init="reward_bound").delta
    true = _weighting("discor", agent, mdp, delta_init="true_error").delta
    assert (bound >= true - 1e-9).all()
    assert (bound > 0).all()


def test_oracle_weights_by_an_independent_route():
    mdp = build_mdp("cliffwalk")
    gamma, alpha = 0.95, 0.1
    rng = np.random.default_rng(2)
    Q = rng.normal(size=(26, 2))
    agent = FixedAgent(Q, gamma, alpha)
    w = _weighting("discor_oracle", agent, mdp, tau_rule="mean_exponent").distribution(None).numpy()
    P = mdp.dense_P()
    pi = np.exp(Q / alpha - logsumexp(Q / alpha, axis=1, keepdims=True))
    err = np.abs(Q - mdp.q_star(gamma, alpha))
    x = gamma * np.einsum("sap,pb,pb->sa", P, pi, err)
    expected = np.exp(-x / (x.mean() + 1e-6))
    np.testing.assert_allclose(w, (expected / expected.sum()).ravel(), rtol=1e-5)
    # fixed temperature
    w_fixed = _weighting("discor_oracle", agent, mdp, fixed_tau=True, tau_init=2.0).distribution(None)
    expected = np.exp(-x / 2.0)
    np.testing.assert_allclose(w_fixed.numpy(), (expected / expected.sum()).ravel(), rtol=1e-5)


def test_onpolicy_replay_uniform_and_per_weights():
    mdp = build_mdp("cliffwalk")
    agent = FixedAgent(np.zeros((26, 2)), 0.95, 0.01)
    uniform = _weighting("uniform", agent, mdp).distribution(None)
    assert torch.allclose(uniform, torch.full((52,), 1 / 52))
    # The uniform policy on cliffwalk: half of each state's mass on each action, the start
    # state the likeliest.
    onp = _weighting("onpolicy", agent, mdp).distribution(None).numpy().reshape(26, 2)
    np.testing.assert_allclose(onp[:, 0], onp[:, 1])
    assert onp.sum() == pytest.approx(1.0, abs=1e-6) and onp[0, 0] == onp.max()
    # Start state: Pr(s_t = 0) = 1 at t = 0 and 1/2 after (any step falls back with prob 1/2).
    assert onp[0].sum() == pytest.approx((1 + 49 * 0.5) / 50, rel=1e-6)
    states_only = _weighting("onpolicy", agent, mdp, states_only=True).distribution(None).numpy()
    np.testing.assert_allclose(states_only.reshape(26, 2)[:, 0], onp.sum(1) / onp.sum(1).sum() / 2 * 1, rtol=1e-5)
    # Replay: the running mean of the visitations of all policies so far.
    replay = _weighting("replay", agent, mdp)
    first = replay.distribution(None).numpy()
    agent.Q = np.tile([0.0, 1.0], (26, 1))  # a near-greedy "right" policy
    second = replay.distribution(None).numpy()
    d_right = _weighting("onpolicy", agent, mdp).distribution(None).numpy()
    np.testing.assert_allclose(second, (first + d_right) / 2, rtol=1e-5)
    # PER-like: |f - y| normalised, exponent 1, no importance correction.
    per = _weighting("per", agent, mdp).refit
    got = per(torch.tensor([1.0, -1.0, 3.0]), torch.tensor([0.0, 0.0, 1.0]))
    assert torch.allclose(got, torch.tensor([0.25, 0.25, 0.5]))
