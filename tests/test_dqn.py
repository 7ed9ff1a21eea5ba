"""DQN maths by hand, the epsilon schedule, hard target copies, n-step transitions."""
import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from discor_platform.agents.dqn import DQN, dqn_target, weighted_td_loss
from discor_platform.config.schema import DQNConfig
from discor_platform.envs import EnvSpec
from discor_platform.replay.nstep import NStepAdder


def test_targets_max_double_soft_and_terminal():
    r, d, disc = torch.tensor([1.0, 1.0]), torch.tensor([0.0, 1.0]), torch.tensor([0.5, 0.5])
    qbar = torch.tensor([[1.0, 3.0], [2.0, 0.0]])
    assert dqn_target(r, d, disc, qbar).tolist() == [2.5, 1.0]  # 1 + 0.5*3 ; terminal: r
    online = torch.tensor([[5.0, 0.0], [0.0, 1.0]])  # double DQN picks a=0 in row 0
    assert dqn_target(r, d, disc, qbar, next_q_online=online).tolist() == [1.5, 1.0]
    # soft value T logsumexp(Qbar/T), T = 1: log(e + e^3) = 3.126928
    assert dqn_target(r, d, disc, qbar, temperature=1.0)[0].item() == pytest.approx(1 + 0.5 * 3.126928, abs=1e-6)


def test_weighted_huber_and_squared_loss():
    q, y = torch.tensor([0.0, 0.0]), torch.tensor([0.5, 3.0])
    w = torch.tensor([0.5, 0.5])
    # Huber(0.5) = 0.125, Huber(3) = 2.5 -> 0.5 * 2.625
    assert weighted_td_loss(q, y, w, huber=True).item() == pytest.approx(1.3125)
    assert weighted_td_loss(q, y, w, huber=False).item() == pytest.approx(0.5 * (0.25 + 9.0))


def _dqn(**kw):
    cfg = OmegaConf.structured(DQNConfig(hidden_sizes=[8], **kw))
    return DQN(cfg, EnvSpec((3,), "discrete", 2, None, None, ["t"], False, 10), torch.device("cpu"), warmup_steps=100)


def test_epsilon_schedule():
    agent = _dqn(eps_decay_steps=1000, eps_end=0.1)
    assert [agent.epsilon(s) for s in (0, 100, 600, 1100, 5000)] == pytest.approx([1.0, 1.0, 0.55, 0.1, 0.1])


def test_hard_target_copy_every_period_and_error_target_with_it():
    agent = _dqn(target_update_period=2, optimizer="adam", lr=1e-2)
    batch = {"obs": torch.randn(4, 3), "action": torch.tensor([0, 1, 0, 1]), "reward": torch.ones(4),
             "next_obs": torch.randn(4, 3), "terminated": torch.zeros(4), "discount": torch.full((4,), 0.99)}
    t0 = [p.clone() for p in agent.q_target.parameters()]
    err, err_t = agent.make_error_model(), agent.make_error_model()
    err_t0 = [p.clone() for p in err_t.parameters()]
    agent.update(batch, torch.full((4,), 0.25))
    agent.update_error_target(err_t, err)
    assert all(torch.equal(a, b) for a, b in zip(t0, agent.q_target.parameters()))
    assert all(torch.equal(a, b) for a, b in zip(err_t0, err_t.parameters()))
    agent.update(batch, torch.full((4,), 0.25))
    agent.update_error_target(err_t, err)
    assert all(torch.equal(a, b) for a, b in zip(agent.q.parameters(), agent.q_target.parameters()))
    assert all(torch.equal(a, b) for a, b in zip(err.parameters(), err_t.parameters()))


def test_nstep_transitions_by_hand():
    adder = NStepAdder(3, 0.5, num_envs=1)
    outs = []
    for t, r in enumerate([1.0, 2.0, 3.0, 4.0]):
        outs.append(adder.push(0, np.array([t]), np.array(t), r, np.array([t + 1]), False, t == 3))
    assert outs[0] is None and outs[1] is None
    obs, act, ret, nxt, term, disc = outs[2]
    assert obs.tolist() == [[0]] and ret.tolist() == [1 + 0.5 * 2 + 0.25 * 3] and nxt.tolist() == [[3]]
    assert disc.tolist() == [0.125] and term.tolist() == [0.0]
    # the truncation at t=3 emits s1 (full 3 steps) and flushes s2, s3 with shorter horizons
    obs, act, ret, nxt, term, disc = outs[3]
    assert obs[:, 0].tolist() == [1, 2, 3]
    assert ret.tolist() == pytest.approx([2 + 1.5 + 1.0, 3 + 2.0, 4.0])
    assert nxt[:, 0].tolist() == [4, 4, 4] and disc.tolist() == [0.125, 0.25, 0.5]
    assert term.tolist() == [0.0, 0.0, 0.0]  # truncation still bootstraps


def test_nstep_terminal_flag_and_one_step_identity():
    adder = NStepAdder(3, 0.9, num_envs=1)
    adder.push(0, np.array([0]), np.array(0), 1.0, np.array([1]), False, False)
    out = adder.push(0, np.array([1]), np.array(0), 1.0, np.array([2]), True, False)
    assert out[4].tolist() == [1.0, 1.0] and out[5].tolist() == pytest.approx([0.81, 0.9])
    one = NStepAdder(1, 0.9, num_envs=1).push(0, np.array([0]), np.array(1), 2.0, np.array([5]), False, False)
    assert one[2].tolist() == [2.0] and one[3].tolist() == [[5]] and one[5].tolist() == pytest.approx([0.9])
