"""DisCor against hand-computed numbers on a tiny batch (discor.md, Algorithm 3).

The error model is linear with one known parameter per critic,
Delta_i(s, a) = c_i * s_0 + a_0 with c = (1, 2), so every number below is worked out by hand."""
import contextlib
import math

import pytest
import torch
from omegaconf import OmegaConf
from torch import nn

from discor_platform.agents.sac_losses import polyak_
from discor_platform.config.schema import DisCorConfig
from discor_platform.weighting.discor import DisCor


class LinearError(nn.Module):
    def __init__(self):
        super().__init__()
        self.c = nn.Parameter(torch.tensor([1.0, 2.0]))

    def forward(self, obs, action):
        return self.c[:, None] * obs[:, 0][None] + action[:, 0][None]  # [2, B]


class FakeAgent:
    n_critics, gamma, q_lr = 2, 0.9, 0.1
    resample_error_actions = False
    next_action_distribution = False  # sampled next actions, as SAC's
    compute = staticmethod(contextlib.nullcontext)  # fp32 throughout

    def make_error_model(self):
        return LinearError()

    def propose_next_actions(self, next_obs, shared=False):
        return torch.full((next_obs.shape[0], 1), 0.5), None  # nothing for an update to reuse

    def update_error_target(self, target, online):
        polyak_(target.parameters(), online.parameters(), 0.5)


def _batch():
    return {"obs": torch.tensor([[0.0], [1.0], [2.0]]), "action": torch.tensor([[0.1], [0.2], [0.3]]),
            "next_obs": torch.tensor([[1.0], [2.0], [3.0]]), "terminated": torch.tensor([0.0, 0.0, 1.0]),
            "discount": torch.full((3,), 0.9), "reward": torch.zeros(3)}


def _discor(**kw):
    cfg = OmegaConf.structured(DisCorConfig(**kw))
    return DisCor(cfg, FakeAgent(), torch.device("cpu"))


def _softmax(xs):
    e = [math.exp(x) for x in xs]
    return [v / sum(e) for v in e]


def test_weights_by_hand_with_a_terminal_transition():
    d = _discor()
    weighed = d.weights(None, _batch(), FakeAgent())
    w = weighed.weights
    assert weighed.proposal is None  # FakeAgent proposes nothing for its update
    # Delta_bar_1(s', 0.5) = (1.5, 2.5, 3.5); exponents -(1-d) 0.9 Delta / 10 = (-0.135, -0.225, 0)
    # Delta_bar_2(s', 0.5) = (2.5, 4.5, 6.5); exponents (-0.225, -0.405, 0): the terminal gets 0
    assert w.shape == (2, 3) and not w.requires_grad
    assert w[0].tolist() == pytest.approx(_softmax([-0.135, -0.225, 0.0]), abs=1e-6)
    assert w[1].tolist() == pytest.approx(_softmax([-0.225, -0.405, 0.0]), abs=1e-6)
    assert w[0].tolist() == pytest.approx([0.326961, 0.298820, 0.374219], abs=1e-6)


def test_weights_use_the_temperature_and_the_target_error_model():
    d = _discor()
    with torch.no_grad():
        d.tau.copy_(torch.tensor([1.0, 100.0]))
        d.error_model.c.copy_(torch.tensor([50.0, 50.0]))  # the online model must not matter
    w = d.weights(None, _batch(), FakeAgent()).weights
    assert w[0].tolist() == pytest.approx(_softmax([-1.35, -2.25, 0.0]), abs=1e-6)
    assert w[1].tolist() == pytest.approx(_softmax([-0.0225, -0.0405, 0.0]), abs=1e-6)
    online = _discor(use_online_error_model=True)
    with torch.no_grad():
        online.error_model.c.copy_(torch.tensor([0.0, 0.0]))
    # Delta(s', 0.5) = 0.5 everywhere: exponents -0.045 for the non-terminal rows
    assert online.weights(None, _batch(), FakeAgent()).weights[0].tolist() == pytest.approx(
        _softmax([-0.045, -0.045, 0.0]), abs=1e-6)


def test_uniform_warmup_then_discor_weights():
    d = _discor(uniform_warmup_updates=1)
    info = {"q": torch.zeros(2, 3), "target": torch.zeros(3)}
    warm = d.weights(None, _batch(), FakeAgent())
    assert torch.allclose(warm.weights, torch.full((2, 3), 1 / 3))
    # the error model learns during the warm-up too: Delta_bar(s', 0.5) for its target
    assert torch.allclose(warm.carry, torch.tensor([[1.5, 2.5, 3.5], [2.5, 4.5, 6.5]]), atol=1e-6)
    d.observe(None, _batch(), info, FakeAgent(), warm.carry)
    assert not torch.allclose(d.weights(None, _batch(), FakeAgent()).weights, torch.full((2, 3), 1 / 3))


def test_error_targets_loss_temperature_and_target_update_by_hand():
    d = _discor()
    batch, agent = _batch(), FakeAgent()
    weighed = d.weights(None, batch, agent)  # a'' = 0.5, reused for the error target (DQN-style)
    # the carry is Delta_bar(s', a3) = Delta_bar(s', 0.5) of both critics, for observe
    assert torch.allclose(weighed.carry, torch.tensor([[1.5, 2.5, 3.5], [2.5, 4.5, 6.5]]), atol=1e-6)
    # Different Bellman errors per critic: |Q1 - y| = (1, 0, 1), |Q2 - y| = (2, 3, 1)
    info = {"q": torch.tensor([[1.0, 2.0, 3.0], [0.0, 5.0, 1.0]]), "target": torch.tensor([2.0, 2.0, 2.0])}
    target_before = [p.detach().clone() for p in d.error_target.parameters()]
    out = d.observe(None, batch, info, agent, weighed.carry)
    # t_1 = (1, 0, 1) + 0.9 (1-d) (1.5, 2.5, 3.5) = (2.35, 2.25, 1)
    # t_2 = (2, 3, 1) + 0.9 (1-d) (2.5, 4.5, 6.5) = (4.25, 7.05, 1)
    assert out["discor_target_error_mean1"].item() == pytest.approx((2.35 + 2.25 + 1) / 3, abs=1e-6)
    assert out["discor_target_error_mean2"].item() == pytest.approx((4.25 + 7.05 + 1) / 3, abs=1e-6)
    # Delta_1(s, a) = (0.1, 1.2, 2.3), Delta_2(s, a) = (0.1, 2.2, 4.3)
    # loss_1 = mean(2.25^2, 1.05^2, 1.3^2) = 2.618333; loss_2 = mean(4.15^2, 4.85^2, 3.3^2) = 17.211667
    assert out["discor_error_loss1"].item() == pytest.approx(2.618333, abs=1e-5)
    assert out["discor_error_loss2"].item() == pytest.approx(17.211667, abs=1e-5)
    assert out["discor_delta_mean1"].item() == pytest.approx(1.2, abs=1e-6)
    # tau_i <- 0.995 * 10 + 0.005 * mean Delta_i (the prediction before the optimiser step)
    assert d.tau.tolist() == pytest.approx([9.956, 9.961], abs=1e-6)
    # dloss_i/dc_i > 0 for both (1.0333 and 1.1667): Adam's first step moves c_i by -lr = -0.1
    assert d.error_model.c.tolist() == pytest.approx([0.9, 1.9], abs=1e-6)
    # Delta_bar <- Polyak(0.5) towards Delta, done through the agent's own target rule
    assert d.error_target.c.tolist() == pytest.approx([0.95, 1.95], abs=1e-6)
    # no gradient reached the target model or the weights
    assert all(p.grad is None for p in d.error_target.parameters())
    assert target_before[0].tolist() == [1.0, 2.0]


def test_fixed_temperature_ablation():
    d = _discor(fixed_tau=True)
    carry = d.weights(None, _batch(), FakeAgent()).carry
    d.observe(None, _batch(), {"q": torch.zeros(2, 3), "target": torch.zeros(3)}, FakeAgent(), carry)
    assert d.tau.tolist() == [10.0, 10.0]


def test_nstep_discount_power_or_plain():
    batch = dict(_batch(), discount=torch.full((3,), 0.9 ** 3))
    power = _discor().weights(None, batch, FakeAgent()).weights
    plain = _discor(nstep_discount="plain").weights(None, batch, FakeAgent()).weights
    assert power[0].tolist() == pytest.approx(_softmax([-0.729 * 0.15, -0.729 * 0.25, 0.0]), abs=1e-6)
    assert plain[0].tolist() == pytest.approx(_softmax([-0.135, -0.225, 0.0]), abs=1e-6)


def test_softplus_output_option():
    d = _discor(output="softplus")
    w = d.weights(None, _batch(), FakeAgent()).weights
    sp = [math.log1p(math.exp(v)) for v in (1.5, 2.5)]
    assert w[0].tolist() == pytest.approx(_softmax([-0.09 * sp[0], -0.09 * sp[1], 0.0]), abs=1e-6)


def test_state_round_trip():
    d = _discor()
    carry = d.weights(None, _batch(), FakeAgent()).carry
    d.observe(None, _batch(), {"q": torch.ones(2, 3), "target": torch.zeros(3)}, FakeAgent(), carry)
    e = _discor()
    e.load_state_dict(d.state_dict())
    assert torch.equal(e.tau, d.tau) and e.learning_steps == 1
    assert torch.equal(e.error_model.c, d.error_model.c) and torch.equal(e.error_target.c, d.error_target.c)
    assert e.optimizer.state_dict()["state"][0]["step"] == d.optimizer.state_dict()["state"][0]["step"]


def test_real_agents_supply_error_models_one_layer_deeper():
    from discor_platform.agents.dqn import DQN
    from discor_platform.agents.sac import SAC
    from discor_platform.config.schema import DQNConfig, SACConfig
    from discor_platform.envs import EnvSpec

    sac = SAC(OmegaConf.structured(SACConfig(hidden_sizes=[16, 16])),
              EnvSpec((3,), "continuous", 2, None, None, ["t"], False, 10), torch.device("cpu"))
    err = sac.make_error_model()
    assert [layer.weight.shape[1:] for layer in err.net.layers] == [(16, 5), (16, 16), (16, 16), (1, 16)]
    assert err.net.n == 2 and err(torch.zeros(4, 3), torch.zeros(4, 2)).shape == (2, 4)
    dqn = DQN(OmegaConf.structured(DQNConfig(hidden_sizes=[16])),
              EnvSpec((4,), "discrete", 3, None, None, ["t"], False, 10), torch.device("cpu"))
    derr = dqn.make_error_model()
    linears = [m for m in derr.net.head if isinstance(m, nn.Linear)]
    assert [tuple(layer.weight.shape) for layer in linears] == [(16, 4), (16, 16), (3, 16)]
    assert derr(torch.zeros(5, 4), torch.tensor([0, 1, 2, 0, 1])).shape == (1, 5)
    cnn = DQN(OmegaConf.structured(DQNConfig()), EnvSpec((4, 84, 84), "discrete", 6, None, None, ["t"], False, 10),
              torch.device("cpu"))
    cerr = cnn.make_error_model()
    assert cerr.net.torso is not cnn.q.torso  # its own torso, not shared with Q
    assert cerr(torch.zeros(2, 4, 84, 84, dtype=torch.uint8), torch.tensor([0, 5])).shape == (1, 2)
