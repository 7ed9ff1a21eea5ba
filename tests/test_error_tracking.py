"""DisCor's Delta against the true error: the statistics on tables worked out by hand, the
replay-based exact DisCor against a hand computation, and the Monte-Carlo return-to-go of
an episode by hand."""
import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from discor_platform.config.schema import WEIGHTING_SCHEMAS
from discor_platform.evaluation.error_tracking import (discounted_returns_to_go, exact_error_stats, mc_error_stats,
                                                       soft_returns_to_go, spearman, tail_steps, total_variation)
from discor_platform.tabular.mdp import visitation
from discor_platform.weighting.exact import make_exact_weighting

from conftest import FixedAgent, chain_mdp


def test_exact_statistics_on_a_three_state_table_by_hand():
    delta = np.array([[1.0, 0.0], [2.0, 3.0], [0.5, 4.0]])
    error = np.array([[0.5, 0.2], [2.0, 1.0], [1.5, 5.0]])
    d = np.array([[0.1, 0.2], [0.3, 0.1], [0.2, 0.1]])
    stats = exact_error_stats(delta, error, d)
    # Delta >= error at (0,0), (1,0), (1,1): d mass 0.1 + 0.3 + 0.1
    assert stats["delta_covers_frac"] == pytest.approx(0.5)
    assert stats["delta_value_error"] == pytest.approx(0.1 + 0 + 0.6 + 0.3 + 0.1 + 0.4)
    # ranks: delta [3, 1, 4, 5, 2, 6], error [2, 1, 5, 3, 4, 6]: sum d^2 = 1+0+1+4+4+0 = 10
    assert stats["delta_spearman"] == pytest.approx(1 - 6 * 10 / (6 * 35))


def test_spearman_is_undefined_for_a_constant_estimate_and_averages_ties():
    assert np.isnan(spearman(np.zeros(5), np.arange(5.0)))  # Delta_0 = 0
    assert spearman([1, 1, 2], [1, 2, 3]) == pytest.approx(np.sqrt(3) / 2)  # ranks (1.5, 1.5, 3)
    assert total_variation([0.5, 0.5, 0], [0, 0.5, 0.5]) == pytest.approx(0.5)


def _discor(agent, mdp, name="discor", **kw):
    cfg = OmegaConf.structured(WEIGHTING_SCHEMAS[name])  # its schema names its class
    for k, v in kw.items():
        cfg[k] = v
    return make_exact_weighting(cfg, agent, mdp, "cpu")


@pytest.mark.parametrize("rule", ["mean_exponent", "moving_average"])
def test_exact_discor_on_the_replay_base_by_hand(rule):
    """tau from the mean exponent under the base, or the paper's moving average of E_base[Delta]
    (tau_0 = 10, eta = 0.1: tau_1 = 9 after Delta_0 = 0, the weights of k = 1 at tau 9)."""
    mdp = chain_mdp()
    gamma = 0.5
    agent = FixedAgent(np.zeros((3, 2)), gamma, 0.0)
    w = _discor(agent, mdp, exact_base="replay", tau_rule=rule, tau_rate=0.1)
    # k = 0: Delta_0 = 0, so the weights are the base itself, d^{pi_0} (uniform pi_0 here)
    d0 = visitation(mdp, np.full((3, 2), 0.5))
    np.testing.assert_allclose(w.distribution(None).numpy(), d0.ravel(), rtol=1e-6)
    Q1 = np.array([[0, 1], [2, 0], [0, 3]], float)
    Y0 = np.array([[0.5, 1], [1, 0], [0, 1]], float)
    w.observe({"q": torch.tensor(Q1.ravel())[None], "target": torch.tensor(Y0.ravel())})
    agent.Q = Q1  # greedy pi_1: s0 -> right, s1 -> stay, s2 -> right
    d1 = visitation(mdp, np.array([[0, 1], [1, 0], [0, 1]], float))
    base = (d0 + d1) / 2  # the replay mixture: the mean of d^{pi_0} and d^{pi_1}
    next_error = np.array([[0, 0.5], [0.5, 1], [1, 1]])  # gamma P^{pi_1} Delta_1 (test_tabular_fqi)
    tau = (base * next_error).sum() + 1e-6 if rule == "mean_exponent" else 9.0
    expected = base * np.exp(-next_error / tau)
    np.testing.assert_allclose(w.distribution(None).numpy(), (expected / expected.sum()).ravel(),
                               rtol=1e-5, atol=1e-7)
    assert w.tau == pytest.approx(tau, rel=1e-6)
    if rule == "moving_average":  # the next tau moves towards the base's mean of Delta_1
        delta1 = np.array([[0.5, 0], [1, 0], [0, 2]])
        w.observe({"q": torch.tensor(Q1.ravel())[None], "target": torch.tensor(Q1.ravel())})
        assert w.tau == pytest.approx(0.9 * 9.0 + 0.1 * (base * delta1).sum(), rel=1e-6)


def test_the_oracle_tracks_the_true_error_exactly():
    mdp = chain_mdp()
    agent = FixedAgent(np.array([[0, 1], [2, 0], [0, 3]], float), 0.5, 0.1)
    oracle = _discor(agent, mdp, name="discor_oracle")
    error = np.abs(agent.Q - mdp.q_star(0.5, 0.1))
    np.testing.assert_allclose(oracle.error_estimate(), error)
    oracle.distribution(None)
    assert oracle.weights_tv_oracle() == pytest.approx(0.0, abs=1e-12)
    discor = _discor(agent, mdp, tau_init=0.1)  # Delta_0 = 0: uniform weights against the oracle's at tau 0.1
    discor.distribution(None)
    assert discor.weights_tv_oracle() > 0.01


def test_discounted_return_to_go_of_an_episode_by_hand():
    g = discounted_returns_to_go(np.array([1.0, 0.0, 2.0, -1.0]), 0.5)
    # G_3 = -1; G_2 = 2 - 0.5; G_1 = 0 + 0.5 * 1.5; G_0 = 1 + 0.5 * 0.75
    np.testing.assert_allclose(g, [1.375, 0.75, 1.5, -1.0])


def test_soft_return_to_go_adds_the_entropy_bonus_from_the_next_step_on_by_hand():
    # G_t = r_t + sum_{j>=1} gamma^j (r_{t+j} + b_{t+j}); G_0 = 1 + 0.5 (0 + 1) + 0.25 (2 - 1)
    g = soft_returns_to_go(np.array([1.0, 0.0, 2.0]), np.array([5.0, 1.0, -1.0]), 0.5)
    np.testing.assert_allclose(g, [1.75, 0.5, 2.0])
    # gamma^H <= 1e-3: 0.5^10 = 0.00098 (0.5^9 = 0.0020); 0.99^688 = 0.000998 (0.99^687 = 0.00101)
    assert tail_steps(0.5) == 10 and tail_steps(0.99) == 688


def test_monte_carlo_statistics_by_hand():
    q = np.array([[1.0, 2.0, 3.0], [0.0, 2.0, 5.0]])     # two critics at three (s, a)
    delta = np.array([[0.5, 0.1, 2.0], [1.0, 0.0, 1.0]])
    g = np.array([1.5, 2.0, 1.0])
    stats = mc_error_stats(q, g, delta)
    # |Q - G| = [[0.5, 0, 2], [1.5, 0, 4]]
    assert stats["mc_q_abs_error"] == pytest.approx(8.0 / 6)
    assert stats["mc_return_to_go_mean"] == pytest.approx(1.5)
    assert stats["mc_delta_mean"] == pytest.approx(4.6 / 6)
    assert stats["mc_delta_covers_frac"] == pytest.approx(4 / 6)  # 0.5>=0.5, 0.1>=0, 2>=2, 0>=0
    # critic 1: delta ranks [2, 1, 3], error [2, 1, 3] -> 1; critic 2: [2.5, 1, 2.5] vs [2, 1, 3] -> sqrt(3)/2
    assert stats["mc_delta_spearman"] == pytest.approx((1 + np.sqrt(3) / 2) / 2)
    assert "mc_delta_mean" not in mc_error_stats(q, g, None)


class _CountingEnv:
    """Reward t + 1 at step t, observation = the step index; a true terminal after ``end``
    steps, or a truncation at the horizon it was built with (the Monte-Carlo env)."""

    def __init__(self, horizon: int, end=None, reward=None):
        self.horizon, self.end, self.reward, self.t = horizon, end, reward, 0

    def reset(self, seed=None):
        self.t = 0
        return np.array([0.0]), {}

    def step(self, action):
        r = float(self.t + 1) if self.reward is None else self.reward
        self.t += 1
        terminal = self.end is not None and self.t == self.end
        return np.array([float(self.t)]), r, terminal, self.t == self.horizon and not terminal, {}

    def close(self):
        pass


class _BonusAgent:
    """Action 0 with entropy bonus b at every step."""

    def __init__(self, b: float):
        self.b = b

    def mc_policy(self, obs):
        return np.zeros(len(obs), dtype=np.int64), np.full(len(obs), self.b)


@pytest.mark.parametrize("end", [None, 2])
def test_the_monte_carlo_check_runs_past_the_time_limit_and_keeps_its_first_steps(end):
    from discor_platform.evaluation.monte_carlo import MonteCarloCheck

    seen, horizons = [], []

    def probe(obs, actions):
        seen.append(obs[:, 0].tolist())
        return np.zeros((1, len(obs))), np.full((1, len(obs)), 3.0)  # Q = 0, Delta = 3

    def make(horizon):
        horizons.append(horizon)
        return _CountingEnv(horizon, end)

    gamma, b = 0.5, 1.0
    check = MonteCarloCheck(make, time_limit=3, seed=0, episodes=2, probe=probe, gamma=gamma)
    row = check.run(_BonusAgent(b), step=0)
    assert horizons == [3 + 10]  # T + H, H = 10 for gamma 0.5
    rewards = [1.0, 2.0] if end else [float(t + 1) for t in range(13)]
    # by the definition, summed term by term: G_t = r_t + sum_{j>=1} gamma^j (r_{t+j} + b)
    g = [rewards[t] + sum(gamma ** j * (rewards[t + j] + b) for j in range(1, len(rewards) - t))
         for t in range(len(rewards))][:3]
    assert seen == [[0.0, 1.0] if end else [0.0, 1.0, 2.0]] * 2  # Q at the states the actions were taken in
    assert row["mc_return_to_go_mean"] == pytest.approx(np.mean(g))
    assert row["mc_q_abs_error"] == pytest.approx(np.mean(g))
    assert row["mc_delta_covers_frac"] == pytest.approx(np.mean(np.array(g) <= 3.0))


def test_the_kept_pairs_miss_at_most_a_thousandth_of_the_infinite_return():
    from discor_platform.evaluation.monte_carlo import MonteCarloCheck

    # reward 1 forever, no bonus: Q = 1 / (1 - gamma) = 10 at every (s, a)
    check = MonteCarloCheck(lambda h: _CountingEnv(h, reward=1.0), time_limit=5, seed=0, episodes=1,
                            probe=lambda o, a: (np.full((1, len(o)), 10.0), None), gamma=0.9)
    row = check.run(_BonusAgent(0.0), step=0)
    assert 10 * (1 - 1e-3) <= row["mc_return_to_go_mean"] < 10
    assert row["mc_q_abs_error"] <= 10 * 1e-3
