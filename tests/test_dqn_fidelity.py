"""The DQN path against the paper: DisCor's next action under a soft policy (the exact
expectation sum_a' pi(a'|s') Delta_bar(s', a')), the two readings of the greedy next action
(online or target network), and Dopamine's RMSProp, each against a computation written out
here in numpy, not the code's own output."""
import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from discor_platform.agents.dqn import DQN
from discor_platform.agents.rmsprop import DopamineRMSprop
from discor_platform.config.schema import DisCorConfig, DQNConfig
from discor_platform.envs import EnvSpec
from discor_platform.weighting.discor import DisCor

CPU = torch.device("cpu")
SPEC = EnvSpec((3,), "discrete", 4, None, None, ["t"], False, 10)


def _agent(**kw):
    torch.manual_seed(0)
    cfg = OmegaConf.structured(DQNConfig(hidden_sizes=[8], optimizer="adam", lr=1e-2, **kw))
    agent = DQN(cfg, SPEC, CPU)
    with torch.no_grad():  # online and target differ, so the two readings pick different actions
        for p in agent.q_target.parameters():
            p.add_(torch.randn_like(p))
    return agent


def _batch(B=6):
    g = torch.Generator().manual_seed(1)
    return {"obs": torch.randn(B, 3, generator=g), "action": torch.randint(0, 4, (B,), generator=g),
            "reward": torch.randn(B, generator=g), "next_obs": torch.randn(B, 3, generator=g),
            "terminated": torch.tensor([0.0, 1.0, 0.0, 0.0, 0.0, 0.0][:B]), "discount": torch.full((B,), 0.9)}


def _by_hand(agent, discor, batch, policy_net, temperature):
    """Weights and error targets from loops over actions (numpy, float64)."""
    with torch.no_grad():
        q_next = policy_net(batch["next_obs"]).double().numpy()
        delta_next = discor.error_target.net(batch["next_obs"]).double().numpy()
        info_q = agent.q(batch["obs"]).double().numpy()[np.arange(len(batch["action"])), batch["action"].numpy()]
    B, A = q_next.shape
    expected = np.zeros(B)
    for b in range(B):
        if temperature > 0:
            z = np.exp((q_next[b] - q_next[b].max()) / temperature)
            pi = z / z.sum()
        else:
            pi = np.zeros(A)
            pi[np.argmax(q_next[b])] = 1.0
        expected[b] = sum(pi[a] * delta_next[b, a] for a in range(A))
    bootstrap = (1 - batch["terminated"].double().numpy()) * 0.9
    x = -bootstrap * expected / 10.0  # tau_0 = 10
    weights = np.exp(x - x.max()) / np.exp(x - x.max()).sum()
    return weights, expected, bootstrap, info_q


@pytest.mark.parametrize("reading", ["online", "target"])
@pytest.mark.parametrize("temperature", [0.0, 0.5])
def test_discor_dqn_weights_and_error_targets_by_hand(reading, temperature):
    agent = _agent(alpha=temperature, error_next_action=reading, gamma=0.9, double=temperature == 0)
    discor = DisCor(OmegaConf.structured(DisCorConfig()), agent, CPU)
    batch = _batch()
    policy_net = agent.q if reading == "online" else agent.q_target
    weights, expected, bootstrap, q_before = _by_hand(agent, discor, batch, policy_net, temperature)
    weighed = discor.weights(None, batch, agent)
    np.testing.assert_allclose(weighed.weights[0].numpy(), weights, rtol=1e-5)
    # double DQN (temperature 0 here) under the online reading reuses the proposal's Q(s', .)
    assert (weighed.proposal is not None) == (reading == "online" and temperature == 0)
    info = agent.update(batch, weighed.weights[0], weighed.proposal)
    y = info["target"].double().numpy()
    stats = discor.observe(None, batch, info, agent, weighed.carry)
    # the error target |Q(s, a) - y| + gamma (1 - d) E_pi Delta_bar(s', .), Q before the step
    target = np.abs(q_before - y) + bootstrap * expected
    np.testing.assert_allclose(weighed.carry[0].double().numpy(), expected, rtol=1e-5)
    assert stats["discor_target_error_mean1"].item() == pytest.approx(target.mean(), rel=1e-5)


def test_the_two_readings_pick_different_greedy_actions_here():
    agent = _agent()
    with torch.no_grad():
        online = agent.q(_batch()["next_obs"]).argmax(-1)
        target = agent.q_target(_batch()["next_obs"]).argmax(-1)
    assert not torch.equal(online, target)  # so the test above tells the readings apart


def test_double_dqn_reuses_the_online_pass_and_gets_the_same_target():
    batch = _batch()
    a, b = _agent(double=True), _agent(double=True)
    c = _agent(double=True)
    probs, proposal = a.propose_next_actions(batch["next_obs"])  # Q(s', .) for the double-DQN target
    with torch.no_grad():
        assert torch.equal(proposal, a.q(batch["next_obs"])) and probs.shape == proposal.shape
    ya = a.update(batch, torch.full((6,), 1 / 6), proposal)["target"]
    yb = b.update(batch, torch.full((6,), 1 / 6))["target"]  # its own online pass
    assert torch.equal(ya, yb)
    # the target's argmax is the proposal's: a proposal preferring other actions gives another target
    yc = c.update(batch, torch.full((6,), 1 / 6), -proposal)["target"]
    assert not torch.equal(yc, yb)


def test_dopamine_rmsprop_a_few_steps_by_hand():
    theta0 = np.array([0.5, -1.0, 2.0])
    grads = [np.array([0.1, -0.2, 1e-3]), np.array([-0.3, 0.1, 1e-3]), np.array([0.2, 0.0, -1e-3])]
    lr, rho, eps = 2.5e-4, 0.95, 1e-5
    theta, ms, mg = theta0.copy(), np.ones(3), np.zeros(3)  # TF1: ms starts at 1
    p = torch.nn.Parameter(torch.tensor(theta0, dtype=torch.float64))
    opt = DopamineRMSprop([p], lr=lr, alpha=rho, eps=eps)
    for g in grads:
        ms = rho * ms + (1 - rho) * g ** 2
        mg = rho * mg + (1 - rho) * g
        theta = theta - lr * g / np.sqrt(ms - mg ** 2 + eps)
        p.grad = torch.tensor(g)
        opt.step()
        np.testing.assert_allclose(p.detach().numpy(), theta, rtol=1e-12, atol=1e-15)
    # torch's RMSprop (eps outside the root, ms from 0) takes a different step
    q = torch.nn.Parameter(torch.tensor(theta0, dtype=torch.float64))
    torch_opt = torch.optim.RMSprop([q], lr=lr, alpha=rho, eps=eps, centered=True)
    q.grad = torch.tensor(grads[0])
    torch_opt.step()
    first = theta0 - lr * grads[0] / np.sqrt(rho + (1 - rho) * grads[0] ** 2 - ((1 - rho) * grads[0]) ** 2 + eps)
    assert not np.allclose(q.detach().numpy(), first, rtol=1e-6)


def test_dopamine_rmsprop_with_momentum_by_hand():
    lr, rho, eps, mu = 0.1, 0.9, 1e-5, 0.5
    p = torch.nn.Parameter(torch.tensor([1.0], dtype=torch.float64))
    opt = DopamineRMSprop([p], lr=lr, alpha=rho, eps=eps, momentum=mu)
    theta, ms, mg, mom = 1.0, 1.0, 0.0, 0.0
    for g in (0.5, -0.25):
        ms, mg = rho * ms + (1 - rho) * g * g, rho * mg + (1 - rho) * g
        mom = mu * mom + lr * g / np.sqrt(ms - mg * mg + eps)
        theta -= mom
        p.grad = torch.tensor([g], dtype=torch.float64)
        opt.step()
    assert p.item() == pytest.approx(theta, rel=1e-12)


def test_dqn_uses_dopamine_rmsprop_by_default_and_torch_by_name():
    assert isinstance(_agent_opt("rmsprop"), DopamineRMSprop)
    assert isinstance(_agent_opt("rmsprop_torch"), torch.optim.RMSprop)


def _agent_opt(name):
    cfg = OmegaConf.structured(DQNConfig(hidden_sizes=[8]))
    cfg.optimizer = name
    return DQN(cfg, SPEC, CPU).opt.opt
