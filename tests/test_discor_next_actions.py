"""DisCor's next actions a' ~ pi(.|s') (discor.md, Algorithm 3): which sample enters the weights and the
error target, shared with the critic target or drawn afresh; and the weight statistics by hand."""
import pytest
import torch
from omegaconf import OmegaConf

from discor_platform.config.schema import DisCorConfig
from discor_platform.weighting.discor import DisCor
from test_discor import FakeAgent, _batch, _discor, _softmax


class ResamplingAgent(FakeAgent):
    """SAC-style: the error target uses a second, independent next-action sample a3."""
    resample_error_actions = True
    calls = 0

    def propose_next_actions(self, next_obs, shared=False):
        n = next_obs.shape[0] // 2  # called once on [s'; s'] for a'' and a3 together
        self.calls += 1
        return torch.cat([torch.full((n, 1), 0.5), torch.full((n, 1), 1.5)]), None


def test_error_target_uses_a_fresh_action_sample_when_the_agent_resamples():
    d, agent = _discor(), ResamplingAgent()  # independent is the default
    weighed = d.weights(None, _batch(), agent)
    w = weighed.weights
    assert w[0].tolist() == pytest.approx(_softmax([-0.135, -0.225, 0.0]), abs=1e-6)  # a'' = 0.5
    info = {"q": torch.tensor([[1.0, 2.0, 3.0], [0.0, 5.0, 1.0]]), "target": torch.tensor([2.0, 2.0, 2.0])}
    out = d.observe(None, _batch(), info, agent, weighed.carry)
    # a3 = 1.5: t_1 = (1, 0, 1) + 0.9 (1-d) (2.5, 3.5, .) = (3.25, 3.15, 1)
    assert out["discor_target_error_mean1"].item() == pytest.approx((3.25 + 3.15 + 1) / 3, abs=1e-6)
    assert agent.calls == 1


def test_weight_statistics_by_hand():
    from discor_platform.weighting import UNIFORM_WEIGHT_STATS, weight_stats

    w = torch.tensor([[0.5, 0.25, 0.25, 0.0]])
    td = torch.tensor([[4.0, -2.0, 2.0, 0.0]])
    out = weight_stats(w, td)
    # ESS = 1 / (4 * (0.25 + 0.0625 + 0.0625)) = 2/3; max relative to the mean 0.5 / 0.25 = 2
    assert out["weight_ess"].item() == pytest.approx(2 / 3)
    assert out["weight_max"].item() == pytest.approx(2.0)
    # |td| = (4, 2, 2, 0) is w * 8 exactly: correlation 1
    assert out["weight_td_corr"].item() == pytest.approx(1.0)
    uniform = weight_stats(torch.full((4,), 0.25), td)
    assert uniform["weight_ess"].item() == pytest.approx(1.0) and uniform["weight_td_corr"].item() == 0.0
    # what the trainer logs for uniform replay without computing it
    for k, v in UNIFORM_WEIGHT_STATS.items():
        assert uniform[k].item() == pytest.approx(v), k


@pytest.mark.parametrize("weights_shape", [(3, 2, 8), (3, 8)], ids=["per_critic", "shared"])
def test_weight_statistics_over_a_seed_axis_are_each_seeds_own(weights_shape):
    """Fused seeds log the statistics of all seeds in one call: seed k's entry is the
    statistic of seed k's weights and TD errors alone (checked by hand above)."""
    from discor_platform.weighting import weight_stats

    g = torch.Generator().manual_seed(0)
    w = torch.rand(weights_shape, generator=g)
    w = w / w.sum(-1, keepdim=True)
    td = torch.randn(3, 2, 8, generator=g)
    together = weight_stats(w, td)
    for k in range(3):
        alone = weight_stats(w[k], td[k])
        for name, v in together.items():
            assert v.shape == (3,)
            assert v[k].item() == pytest.approx(alone[name].item(), rel=1e-6), name


class SharingAgent(FakeAgent):
    """SAC-style agent asked for one shared next-action sample a' = 0.5 (next_actions=shared)."""
    resample_error_actions = True

    def __init__(self):
        self.asked = []

    def propose_next_actions(self, next_obs, shared=False):
        self.asked.append((next_obs.shape[0], shared))
        return torch.full((next_obs.shape[0], 1), 0.5), "for the update"


def test_shared_next_action_serves_weights_and_error_target():
    d, agent = _discor(next_actions="shared"), SharingAgent()
    weighed = d.weights(None, _batch(), agent)
    w = weighed.weights
    assert agent.asked == [(3, True)]  # one B-row proposal, whose value goes on to the agent's update
    assert weighed.proposal == "for the update"
    assert w[0].tolist() == pytest.approx(_softmax([-0.135, -0.225, 0.0]), abs=1e-6)
    assert w[1].tolist() == pytest.approx(_softmax([-0.225, -0.405, 0.0]), abs=1e-6)
    info = {"q": torch.tensor([[1.0, 2.0, 3.0], [0.0, 5.0, 1.0]]), "target": torch.tensor([2.0, 2.0, 2.0])}
    out = d.observe(None, _batch(), info, agent, weighed.carry)
    # the same a' = 0.5: t_1 = (1, 0, 1) + 0.9 (1-d) (1.5, 2.5, .) = (2.35, 2.25, 1)
    assert out["discor_target_error_mean1"].item() == pytest.approx((2.35 + 2.25 + 1) / 3, abs=1e-6)
    # t_2 = (2, 3, 1) + 0.9 (1-d) (2.5, 4.5, .) = (4.25, 7.05, 1)
    assert out["discor_target_error_mean2"].item() == pytest.approx((4.25 + 7.05 + 1) / 3, abs=1e-6)


def _sac_and_batch(seed=0):
    from discor_platform.agents.sac import SAC
    from discor_platform.config.schema import SACConfig
    from discor_platform.envs import EnvSpec

    torch.manual_seed(seed)
    sac = SAC(OmegaConf.structured(SACConfig(hidden_sizes=[16, 16])),
              EnvSpec((3,), "continuous", 2, None, None, ["t"], False, 10), torch.device("cpu"))
    g = torch.Generator().manual_seed(seed)
    B = 6
    batch = {"obs": torch.randn(B, 3, generator=g), "action": torch.rand(B, 2, generator=g) * 2 - 1,
             "next_obs": torch.randn(B, 3, generator=g), "reward": torch.randn(B, generator=g),
             "terminated": torch.tensor([0.0, 1.0, 0.0, 0.0, 0.0, 1.0]), "discount": torch.full((B,), 0.99)}
    return sac, batch


@pytest.mark.parametrize("next_actions", ["shared", "independent"])
def test_sac_critic_target_and_discor_see_the_same_next_action_when_shared(next_actions):
    """With a real SAC: shared, the critic target bootstraps from the a' at which DisCor
    evaluated Delta_bar (the target recomputed by hand from that a' and its log-density),
    and the actor runs on B next rows once; independent, on 2B rows for DisCor and B more
    rows for the target (three passes, as the public ports)."""
    import copy as copy_

    sac, batch = _sac_and_batch()
    d = DisCor(OmegaConf.structured(DisCorConfig(next_actions=next_actions)), sac, torch.device("cpu"))
    rows = []
    hook = sac.actor.register_forward_hook(lambda m, inp, out: rows.append(inp[0].shape[0]))
    critic_target = copy_.deepcopy(sac.critic_target)  # before the update's Polyak step
    alpha = sac.log_alpha.detach().exp()  # and before its temperature step
    weighed = d.weights(None, batch, sac)
    w, shared = weighed.weights, weighed.proposal
    info = sac.update(batch, w, shared)
    hook.remove()
    if next_actions == "independent":
        assert shared is None and rows == [12, 6, 6]
        return
    assert rows == [6, 6]  # DisCor's a' (handed to update), then a ~ pi(.|s) for the actor loss
    a_next, logp_next = shared
    with torch.no_grad():
        qbar = critic_target(batch["next_obs"], a_next)  # [2, B]
        y = batch["reward"] + 0.99 * (1 - batch["terminated"]) * (qbar.min(0).values - alpha * logp_next)
        delta_bar = d.error_target(batch["next_obs"], a_next)  # Delta_bar did not move before observe
        x = -(1 - batch["terminated"]) * sac.gamma * delta_bar / 10.0
    assert info["target"].tolist() == pytest.approx(y.tolist(), abs=1e-5)
    torch.testing.assert_close(w, torch.softmax(x, -1), atol=1e-6, rtol=0)
    torch.testing.assert_close(weighed.carry, delta_bar, atol=1e-6, rtol=0)


def _dqn_and_batch():
    from discor_platform.agents.dqn import DQN
    from discor_platform.config.schema import DQNConfig
    from discor_platform.envs import EnvSpec

    torch.manual_seed(0)
    dqn = DQN(OmegaConf.structured(DQNConfig(hidden_sizes=[8], double=True, error_next_action="online")),
              EnvSpec((3,), "discrete", 4, None, None, ["t"], False, 10), torch.device("cpu"))
    g = torch.Generator().manual_seed(1)
    batch = {"obs": torch.randn(6, 3, generator=g), "action": torch.randint(0, 4, (6,), generator=g),
             "reward": torch.randn(6, generator=g), "next_obs": torch.randn(6, 3, generator=g),
             "terminated": torch.zeros(6), "discount": torch.full((6,), 0.9)}
    return dqn, batch


@pytest.mark.parametrize("agent_name", ["sac", "double_dqn"])
def test_the_step_s_values_travel_in_the_weighed_not_on_the_objects(agent_name):
    """A learning step (weighting.learning_step, as the loop runs it) hands the agent's proposal
    and Delta_bar(s', a3) on as values: the agent and DisCor hold no attribute afterwards that
    they did not hold before (the proposal once was one: SAC's a', double DQN's Q(s', .))."""
    from discor_platform.weighting import learning_step

    agent, batch = _sac_and_batch() if agent_name == "sac" else _dqn_and_batch()
    d = DisCor(OmegaConf.structured(DisCorConfig(next_actions="shared")), agent, torch.device("cpu"))
    def attributes():  # every attribute's object: one set or replaced between the calls shows
        return {k: id(v) for k, v in vars(agent).items()}, {k: id(v) for k, v in vars(d).items()}

    before = attributes()
    weighed = d.weights(None, batch, agent)
    assert attributes() == before
    assert weighed.proposal is not None and weighed.carry.shape == (agent.n_critics, 6)
    learning_step(d, agent, None, batch)
    assert (set(attributes()[0]), set(attributes()[1])) == (set(before[0]), set(before[1]))


def test_the_learning_step_hands_sac_its_shared_next_action():
    """Through learning_step, shared: the actor runs on B next rows once (DisCor's a', which the
    critic target then uses), then on B rows for the actor loss; never a third pass."""
    from discor_platform.weighting import learning_step

    sac, batch = _sac_and_batch()
    d = DisCor(OmegaConf.structured(DisCorConfig(next_actions="shared")), sac, torch.device("cpu"))
    rows = []
    hook = sac.actor.register_forward_hook(lambda m, inp, out: rows.append(inp[0].shape[0]))
    learning_step(d, sac, None, batch)
    hook.remove()
    assert rows == [6, 6]
