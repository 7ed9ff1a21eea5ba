"""SAC equations against values computed by hand (numbers worked out in the comments)."""
import math

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from discor_platform.agents import sac_losses
from discor_platform.agents.networks import EnsembleMLP
from discor_platform.agents.sac import SAC
from discor_platform.config.schema import SACConfig
from discor_platform.envs import EnvSpec


def test_tanh_gaussian_log_prob_by_hand():
    # u = 0.5, mean = 0, std = 1: log N = -0.125 - 0.9189385 = -1.0439385;
    # tanh(0.5) = 0.4621172, log(1 - 0.4621172^2) = log(0.7864477) = -0.2402290
    # => log pi = -1.0439385 + 0.2402290 = -0.8037095
    u = torch.tensor([[0.5]])
    lp = sac_losses.tanh_gaussian_log_prob(u, torch.zeros(1, 1), torch.zeros(1, 1))
    assert lp.item() == pytest.approx(-0.8037095, abs=1e-6)
    # two dims sum: second dim u=-1, mean=-0.5, log_std=log(0.5):
    # z = -1, log N = -0.5 - log 0.5 - 0.9189385 = -0.7257914; tanh(-1) = -0.7615942,
    # log(1 - 0.5800257) = -0.8675617 => -0.7257914 + 0.8675617 = 0.1417703
    u = torch.tensor([[0.5, -1.0]])
    lp = sac_losses.tanh_gaussian_log_prob(u, torch.tensor([[0.0, -0.5]]), torch.tensor([[0.0, math.log(0.5)]]))
    assert lp.item() == pytest.approx(-0.8037095 + 0.1417703, abs=1e-6)


def test_tanh_correction_is_finite_for_saturated_actions():
    lp = sac_losses.tanh_gaussian_log_prob(torch.tensor([[30.0]]), torch.tensor([[30.0]]), torch.zeros(1, 1))
    # log(1 - tanh(30)^2) = log(4 e^-60 / (1+e^-60)^2) ~ log 4 - 60 = -58.6137056
    assert lp.item() == pytest.approx(-0.9189385 + 58.6137056, abs=1e-4)


def test_soft_target_uses_min_of_twins_entropy_and_done_mask():
    r = torch.tensor([1.0, 2.0])
    d = torch.tensor([0.0, 1.0])
    next_q = torch.tensor([[3.0, 5.0], [4.0, 1.0]])  # critic 1, critic 2
    logp = torch.tensor([-1.0, 0.5])
    y = sac_losses.soft_target(r, d, 0.9, next_q, logp, alpha=0.2)
    # b=0: 1 + 0.9 * (min(3,4) - 0.2 * -1) = 1 + 0.9 * 3.2 = 3.88 ; b=1 terminal: 2
    assert torch.allclose(y, torch.tensor([3.88, 2.0]))


def test_weighted_bellman_loss():
    q = torch.tensor([[1.0, 2.0], [0.0, 4.0]])
    y = torch.tensor([2.0, 2.0])
    # critic 1 errors (-1, 0), critic 2 errors (-2, 2); weights (0.25, 0.75):
    # 0.25*1 + 0 + 0.25*4 + 0.75*4 = 4.25
    assert sac_losses.weighted_bellman_loss(q, y, torch.tensor([0.25, 0.75])).item() == pytest.approx(4.25)
    # uniform 1/B equals the sum over critics of the MSE: (0.5 + 4) = 4.5
    assert sac_losses.weighted_bellman_loss(q, y, torch.full((2,), 0.5)).item() == pytest.approx(4.5)


def test_actor_and_alpha_losses():
    q_pi = torch.tensor([[1.0, 3.0], [2.0, 0.0]])
    logp = torch.tensor([-1.0, 2.0])
    # mean(0.5*-1 - 1, 0.5*2 - 0) = mean(-1.5, 1.0) = -0.25
    assert sac_losses.actor_loss(q_pi, logp, 0.5).item() == pytest.approx(-0.25)
    log_alpha = torch.tensor(math.log(0.5), requires_grad=True)
    loss = sac_losses.alpha_loss(log_alpha, logp, target_entropy=-1.0)
    # -(log 0.5) * mean(-1 - 1, 2 - 1) = 0.6931472 * -0.5 = -0.3465736
    assert loss.item() == pytest.approx(-0.3465736, abs=1e-6)
    loss.backward()
    # d/dlog_alpha = -mean(logp + target) = 0.5: entropy above target, alpha goes down
    assert log_alpha.grad.item() == pytest.approx(0.5)


def test_polyak_step():
    target, source = [torch.tensor([1.0, 2.0])], [torch.tensor([3.0, -2.0])]
    sac_losses.polyak_(target, source, 0.25)
    assert torch.allclose(target[0], torch.tensor([1.5, 1.0]))  # 0.75*1+0.25*3, 0.75*2-0.5


def test_ensemble_mlp_members_are_independent_linear_nets():
    torch.manual_seed(0)
    net = EnsembleMLP(2, 3, [4], 1)
    x = torch.randn(5, 3)
    out = net(x)
    for i in range(2):
        w0, b0 = net.layers[0].weight[i], net.layers[0].bias[i, 0]
        w1, b1 = net.layers[1].weight[i], net.layers[1].bias[i, 0]
        ref = torch.relu(x @ w0.T + b0) @ w1.T + b1
        assert torch.allclose(out[i], ref, atol=1e-6)


def _numpy_mlp(layers, x):
    for i, (w, b) in enumerate(layers):
        x = x @ w.T + b
        if i < len(layers) - 1:
            x = np.maximum(x, 0)
    return x


def test_sac_update_target_and_td_by_independent_numpy_forward():
    torch.manual_seed(1)
    cfg = OmegaConf.structured(SACConfig(hidden_sizes=[8], log_std_min=-30.0, log_std_max=-30.0, init_alpha=0.1))
    spec = EnvSpec((3,), "continuous", 2, None, None, ["t"], False, 10)
    agent = SAC(cfg, spec, torch.device("cpu"))
    rng = np.random.default_rng(0)
    B = 4
    batch = {"obs": rng.normal(size=(B, 3)), "action": rng.uniform(-1, 1, (B, 2)), "reward": rng.normal(size=B),
             "next_obs": rng.normal(size=(B, 3)), "terminated": np.array([0, 0, 1, 0]), "discount": np.full(B, 0.99)}
    tb = {k: torch.as_tensor(v, dtype=torch.float32) for k, v in batch.items()}
    actor = [(layer.weight.detach().numpy().astype(np.float64), layer.bias.detach().numpy().astype(np.float64))
             for layer in agent.actor.net if isinstance(layer, torch.nn.Linear)]
    crit = [[(layer.weight[i].detach().numpy().astype(np.float64),
              layer.bias[i, 0].detach().numpy().astype(np.float64))
             for layer in agent.critic_target.net.layers] for i in range(2)]
    q_online = [[(layer.weight[i].detach().numpy().astype(np.float64),
                  layer.bias[i, 0].detach().numpy().astype(np.float64))
                 for layer in agent.critic.net.layers] for i in range(2)]
    info = agent.update(tb, torch.full((B,), 1.0 / B))

    # std = e^-30: the policy sample is tanh(mean) to float precision, and
    # log pi = sum_d [-(-30) - 0.5 log 2pi - log(1 - tanh(mean)^2)] (noise term ~ z^2/2, z ~ N(0,1))
    mean = _numpy_mlp(actor, batch["next_obs"])[:, :2]
    a_next = np.tanh(mean)
    sa = np.concatenate([batch["next_obs"], a_next], 1)
    q_next = np.minimum(_numpy_mlp(crit[0], sa), _numpy_mlp(crit[1], sa))[:, 0]
    logp_wo_noise = (30.0 - 0.5 * np.log(2 * np.pi) - np.log(1 - a_next ** 2)).sum(1)
    y_wo_noise = batch["reward"] + 0.99 * (1 - batch["terminated"]) * (q_next - 0.1 * logp_wo_noise)
    # the Gaussian noise term -z^2/2 per dim shifts y by 0.99*0.1*sum z^2/2 (non-negative, small)
    shift = info["target"].numpy() - y_wo_noise
    assert np.all(shift >= -1e-3) and np.all(shift[batch["terminated"] == 0] < 0.99 * 0.1 * 15)
    assert shift[2] == pytest.approx(0.0, abs=1e-5)  # terminal: y = r exactly
    q = np.stack([_numpy_mlp(q_online[i], np.concatenate([batch["obs"], batch["action"]], 1))[:, 0] for i in range(2)])
    np.testing.assert_allclose(info["q"].numpy(), q, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(info["td_error"].numpy(), q - info["target"].numpy()[None], rtol=1e-5, atol=1e-5)
    expected_loss = ((q - info["target"].numpy()[None]) ** 2).mean(1).sum()
    assert info["critic_loss"].item() == pytest.approx(expected_loss, rel=1e-5)


def test_sac_update_moves_target_critic_by_polyak_rate():
    torch.manual_seed(0)
    cfg = OmegaConf.structured(SACConfig(hidden_sizes=[8], target_update_rate=0.1))
    spec = EnvSpec((3,), "continuous", 2, None, None, ["t"], False, 10)
    agent = SAC(cfg, spec, torch.device("cpu"))
    before_t = [p.detach().clone() for p in agent.critic_target.parameters()]
    B = 5
    tb = {"obs": torch.randn(B, 3), "action": torch.rand(B, 2) * 2 - 1, "reward": torch.randn(B),
          "next_obs": torch.randn(B, 3), "terminated": torch.zeros(B), "discount": torch.full((B,), 0.99)}
    agent.update(tb, torch.full((B,), 1.0 / B))
    after = [p.detach() for p in agent.critic.parameters()]
    for t0, t1, p in zip(before_t, agent.critic_target.parameters(), after):
        assert torch.allclose(t1, 0.9 * t0 + 0.1 * p, atol=1e-6)
    assert agent.target_entropy == -2.0
