"""DisCor's temperature (App. H.2, Algorithm 3 line 11) in the modes that tests elsewhere do
not cover: the shared helper, the sampled-mode oracle by hand, and the rule's valid choices."""
from types import SimpleNamespace

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from discor_platform.config.errors import ConfigError
from discor_platform.config.schema import WEIGHTING_SCHEMAS
from discor_platform.tabular import build_mdp
from discor_platform.weighting import temperature
from discor_platform.weighting.tabular_sampled import OracleSampled


def test_moving_average_by_hand_for_floats_and_per_critic_tensors():
    assert temperature.moving_average(10.0, 2.0, 0.005) == pytest.approx(10 - 0.005 * 8)
    assert temperature.moving_average(10.0, 2.0, 0.0) == 10.0       # eta = 0: tau stays tau_0
    assert temperature.moving_average(10.0, 2.0, 1.0) == pytest.approx(2.0)
    tau = torch.tensor([10.0, 4.0])
    out = temperature.moving_average(tau, torch.tensor([0.0, 8.0]), 0.25)
    assert out is tau and torch.allclose(tau, torch.tensor([7.5, 5.0]))  # in place, per critic
    assert temperature.mean_exponent(0.0) > 0


def _sampled_oracle(mdp, Q, **kw):
    cfg = OmegaConf.structured(WEIGHTING_SCHEMAS["discor_oracle"])
    for k, v in kw.items():
        cfg[k] = v
    replay = SimpleNamespace(capacity=8, obs=mdp.features[[0, 1, 2, 3]].astype(np.float32),
                             action=np.array([1, 1, 0, 1]))
    agent = SimpleNamespace(target_version=0, temperature=0.1, gamma=0.95,
                            q_table=lambda features, target: Q)
    w = OracleSampled(cfg, agent, mdp, replay, "cpu")
    w.on_add(np.arange(4))
    return w, agent


def test_sampled_oracle_temperature_is_the_papers_moving_average_by_hand():
    """Batch of the transitions (s, a) = (0, 1), (1, 1), (2, 0), (3, 1) of cliffwalk with next states
    1, 2, 0, 4; tau_0 = 10, eta = 0.5: the weights are softmax(-x / 10), then
    tau_1 = 0.5 * 10 + 0.5 * mean_i |Q - Q*|(s_i, a_i)."""
    mdp = build_mdp("cliffwalk")
    Q = np.random.default_rng(0).normal(size=(26, 2))
    w, agent = _sampled_oracle(mdp, Q, tau_rate=0.5)
    next_states = np.array([1, 2, 0, 4])
    batch = {"next_obs": torch.as_tensor(mdp.features[next_states]), "terminated": torch.zeros(4),
             "discount": torch.full((4,), 0.95)}
    error = np.abs(Q - mdp.q_star(0.95, 0.1))
    pi = np.exp(Q / 0.1 - np.log(np.exp(Q / 0.1).sum(1, keepdims=True)))
    x = 0.95 * (pi[next_states] * error[next_states]).sum(1)
    got = w.weights(np.arange(4), batch, agent).numpy()
    np.testing.assert_allclose(got, np.exp(-x / 10) / np.exp(-x / 10).sum(), rtol=1e-5)
    sa_error = error[[0, 1, 2, 3], [1, 1, 0, 1]]
    assert w.tau == pytest.approx(0.5 * 10 + 0.5 * sa_error.mean())
    assert float(w.observe(None, batch, {}, agent)["discor_tau1"]) == pytest.approx(10.0)  # the tau used
    # the earlier rule, a named variant: the batch mean of the exponent's argument
    old, _ = _sampled_oracle(mdp, Q, tau_rule="mean_exponent")
    old.weights(np.arange(4), batch, agent)
    assert old.tau == pytest.approx(x.mean() + 1e-6, rel=1e-6)


def test_online_discor_refuses_the_tabular_only_rule():
    cfg = OmegaConf.structured(WEIGHTING_SCHEMAS["discor"])
    cfg.tau_rule = "mean_exponent"
    with pytest.raises(ConfigError, match="tabular only.*valid choices here: moving_average"):
        WEIGHTING_SCHEMAS["discor"].check(cfg, "online")
    WEIGHTING_SCHEMAS["discor"].check(cfg, "exact")  # exact mode takes either
    with pytest.raises(Exception, match="moving_average"):
        cfg.tau_rule = "mean"  # not a rule: OmegaConf's Enum names the valid ones


def test_fixed_tau_and_the_mean_exponent_rule_are_refused_together():
    cfg = OmegaConf.structured(WEIGHTING_SCHEMAS["discor"])
    cfg.fixed_tau, cfg.tau_rule = True, "mean_exponent"
    with pytest.raises(ConfigError, match="contradicts tau_rule=mean_exponent"):
        WEIGHTING_SCHEMAS["discor"].check(cfg, "exact")


@pytest.mark.parametrize("name", ["discor", "discor_oracle"])
def test_exact_temperature_resumes_exactly_from_a_checkpointed_state(name):
    """Five iterations straight, against two, a state_dict round trip into a fresh weighting, and
    three more: the same weights and tau bit for bit (the moving tau is part of the state)."""
    from conftest import FixedAgent
    from discor_platform.weighting.exact import make_exact_weighting

    mdp = build_mdp("cliffwalk")
    rng = np.random.default_rng(4)
    tables = [rng.normal(size=(26, 2)) for _ in range(5)]
    cfg = OmegaConf.structured(WEIGHTING_SCHEMAS[name])
    cfg.tau_rate = 0.3

    def iterate(w, agent, k):
        agent.Q = tables[k]
        weights = w.distribution(None).numpy()
        fit = torch.tensor(tables[(k + 1) % 5].ravel())
        w.observe({"q": fit[None], "target": fit + 0.1})
        return weights, w.tau

    agent = FixedAgent(tables[0], 0.95, 0.1)
    straight = make_exact_weighting(cfg, agent, mdp, "cpu")
    full = [iterate(straight, agent, k) for k in range(5)]
    first = make_exact_weighting(cfg, agent, mdp, "cpu")
    for k in range(2):
        iterate(first, agent, k)
    resumed = make_exact_weighting(cfg, agent, mdp, "cpu")
    resumed.load_state_dict(first.state_dict())
    for k in range(2, 5):
        weights, tau = iterate(resumed, agent, k)
        np.testing.assert_array_equal(weights, full[k][0])
        assert tau == full[k][1]
    assert full[4][1] != 10.0  # tau moved


@pytest.mark.parametrize("fixed,rule,for_weights,after", [
    (False, "moving_average", 10.0, 10.0 + 0.1 * (2.0 - 10.0)),  # the paper's rule: tau moves after the weights
    (False, "mean_exponent", 3.0 + 1e-6, 10.0),                   # tau is the exponent's mean, and stays
    (True, "moving_average", 10.0, 10.0),                         # fixed_tau: tau_init throughout
])
def test_one_temperature_rule_for_every_mode_by_hand(fixed, rule, for_weights, after):
    from discor_platform.weighting.temperature import Temperature

    cfg = OmegaConf.structured(WEIGHTING_SCHEMAS["discor"])
    cfg.fixed_tau, cfg.tau_rule, cfg.tau_rate = fixed, rule, 0.1
    t = Temperature(cfg)
    assert t.for_weights(10.0, 3.0) == pytest.approx(for_weights, abs=1e-12)
    assert t.after_weights(10.0, 2.0) == pytest.approx(after, abs=1e-12)
    if rule == "moving_average" and not fixed:  # online: one tau per critic, moved in place
        tau = torch.tensor([10.0, 20.0])
        t.after_weights(tau, torch.tensor([0.0, 0.0]))
        assert tau.tolist() == pytest.approx([9.0, 18.0])
