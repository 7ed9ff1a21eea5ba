"""Seeds trained together (agents/fused.py): K single-seed agents fused into one must make,
update by update, the updates the K agents make on their own (the independent route: the
unfused agents, stepped one by one on the same batches), and each seed's state must read and
write in a single run's format."""
import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from conftest import stack_batches
from discor_platform.agents.sac import SAC
from discor_platform.config.schema import DisCorConfig, SACConfig
from discor_platform.envs import EnvSpec
from discor_platform.protocols import Weighed
from discor_platform.weighting.discor import DisCor

SPEC = EnvSpec((5,), "continuous", 2, None, None, ["t"], False, 100)
# Multi-task (MT10-like): the observation ends with a one-hot of the task; one temperature per task.
SPEC_MT = EnvSpec((5 + 3,), "continuous", 2, None, None, ["a", "b", "c"], False, 100, num_tasks=3)
CPU = torch.device("cpu")


def _agents(K, spec=SPEC, **kw):
    cfg = OmegaConf.structured(SACConfig(hidden_sizes=[16, 16], **kw))
    agents = []
    for k in range(K):
        torch.manual_seed(100 + k)  # as a single run seeds itself before building the agent
        agents.append(SAC(cfg, spec, CPU))
    return agents


def _batch(rng, B=32, tasks=1):
    obs, next_obs = rng.normal(size=(B, 5)), rng.normal(size=(B, 5))
    if tasks > 1:  # s and s' of one task, its one-hot at the end
        one_hot = np.eye(tasks)[rng.integers(tasks, size=B)]
        obs, next_obs = np.hstack([obs, one_hot]), np.hstack([next_obs, one_hot])
    return {"obs": torch.tensor(obs, dtype=torch.float32),
            "action": torch.tensor(rng.uniform(-1, 1, (B, 2)), dtype=torch.float32),
            "reward": torch.tensor(rng.normal(size=B), dtype=torch.float32),
            "next_obs": torch.tensor(next_obs, dtype=torch.float32),
            "terminated": torch.tensor(rng.random(B) < 0.2, dtype=torch.float32),
            "discount": torch.full((B,), 0.99)}


def _params(agent):
    return torch.cat([p.detach().reshape(-1) for m in (agent.actor, agent.critic, agent.critic_target)
                      for p in m.parameters()] + [agent.log_alpha.detach().reshape(-1)])


def _noise_per_seed(K, B, A, seed):
    """The policy noise of each update, drawn per seed so both routes can use the same."""
    g = torch.Generator().manual_seed(seed)
    return torch.randn(K, 2 * B, A, generator=g)


class _Noise:
    """Replace torch.randn_like inside the actor by given noise (one tensor per call)."""

    def __init__(self, monkeypatch):
        self.queue = []
        import discor_platform.agents.sac as sac

        monkeypatch.setattr(sac.torch, "randn_like", lambda t: self.queue.pop(0).reshape(t.shape))


@pytest.mark.parametrize("weighting, tasks", [("uniform", 1), ("discor", 1), ("discor", 3), ("discor_shared", 1)])
def test_fused_updates_equal_the_single_seed_updates(weighting, tasks, monkeypatch):
    """discor_shared: DisCor's a' is the critic target's too, handed to update as the proposal."""
    K, B, steps = 3, 32, 5
    shared = weighting == "discor_shared"
    weighting = "discor" if shared else weighting
    spec = SPEC_MT if tasks > 1 else SPEC
    singles, reference = _agents(K, spec), _agents(K, spec)  # the same seeds: the same initialisation
    if tasks > 1:  # distinct temperatures per task, so using another task's would show in the targets
        for a in singles + reference:
            with torch.no_grad():
                a.log_alpha.copy_(torch.tensor([0.05, 0.2, 1.0]).log())
    dcfg = OmegaConf.structured(DisCorConfig(uniform_warmup_updates=1,
                                             next_actions="shared" if shared else "independent"))
    if weighting == "discor":
        def make_discor(agents):
            out = []
            for k, a in enumerate(agents):
                torch.manual_seed(200 + k)
                out.append(DisCor(dcfg, a, CPU))
            return out
        ref_discor, fused_discor_singles = make_discor(reference), make_discor(singles)
    fused = SAC.fuse(singles)
    if weighting == "discor":
        fused_discor = DisCor.fuse(fused_discor_singles, fused)
    noise = _Noise(monkeypatch)
    rng = np.random.default_rng(0)
    for step in range(steps):
        batches = [_batch(rng, B, tasks) for _ in range(K)]
        eps = _noise_per_seed(K, B, 2, step)
        eps_discor = _noise_per_seed(K, B, 2, 1000 + step)
        # the unfused route, seed by seed
        for k in range(K):
            if weighting == "discor":  # shared: a' ~ pi(.|s') drawn here, for both
                noise.queue = [eps[k][B:]] if shared else [eps_discor[k]]
                w = ref_discor[k].weights(None, batches[k], reference[k])
                assert (w.proposal is not None) == shared
            else:
                w = Weighed(torch.full((B,), 1.0 / B))
            # a ~ pi(.|s), then a' ~ pi(.|s') unless proposed
            noise.queue = [eps[k][:B]] if shared else [eps[k][:B], eps[k][B:]]
            info = reference[k].update(batches[k], w.weights, w.proposal)
            if weighting == "discor":
                ref_discor[k].observe(None, batches[k], info, reference[k], w.carry)
        # the fused route, all seeds at once
        stacked = stack_batches(batches)
        if weighting == "discor":
            noise.queue = [eps[:, B:]] if shared else [eps_discor]
            w = fused_discor.weights(None, stacked, fused)
        else:
            w = Weighed(torch.full((K, B), 1.0 / B))
        noise.queue = [eps[:, :B]] if shared else [eps[:, :B], eps[:, B:]]
        info = fused.update(stacked, w.weights, w.proposal)
        assert noise.queue == []  # every draw made, none more (a third would raise)
        if weighting == "discor":
            stats = fused_discor.observe(None, stacked, info, fused, w.carry)
            assert stats["discor_tau1"].shape == (K,)
        assert info["critic_loss"].shape == (K,) and info["td_error"].shape == (K, 2, B)
    for k in range(K):
        # the single-seed modules are views of the fused stacks: they hold the fused result
        np.testing.assert_allclose(_params(singles[k]).numpy(), _params(reference[k]).numpy(), rtol=1e-4, atol=1e-5)
        assert not torch.equal(_params(singles[k]), _params(singles[(k + 1) % K]))
        if weighting == "discor":
            np.testing.assert_allclose(fused_discor.tau[k].numpy(), ref_discor[k].tau.numpy(), rtol=1e-4)
    if tasks > 1:  # one temperature per task and seed, every one of them trained
        assert fused.log_alpha.shape == (K, tasks)
        start = torch.tensor([0.05, 0.2, 1.0]).log()
        assert all((singles[k].log_alpha != start).all() for k in range(K))


@pytest.mark.parametrize("tasks", [1, 3])
def test_a_seed_state_round_trips_in_the_single_run_format(tasks):
    K = 2
    spec = SPEC_MT if tasks > 1 else SPEC
    singles = _agents(K, spec)
    fused = SAC.fuse(singles)
    rng = np.random.default_rng(1)
    for _ in range(3):
        fused.update(stack_batches([_batch(rng, 32, tasks) for _ in range(K)]), torch.full((K, 32), 1 / 32))
    state = fused.seed_state_dict(1)
    lone = _agents(1, spec)[0]
    lone.load_state_dict(state)  # a single run reads a fused seed's checkpoint
    # the temperatures' Adam moments: one per task, as a single run keeps them
    alpha_moments = lone.alpha_opt.state_dict()["state"][0]["exp_avg"]
    assert alpha_moments.shape == lone.log_alpha.shape == ((tasks,) if tasks > 1 else ())
    np.testing.assert_allclose(alpha_moments.numpy(), fused.alpha_opt.state_dict()["state"][0]["exp_avg"][1].numpy())
    np.testing.assert_allclose(_params(lone).numpy(), _params(singles[1]).numpy())
    assert lone.critic_opt.state_dict()["state"][0]["exp_avg"].shape == lone.critic_opt.flat.shape
    # and a fused run reads it back into another seed's slot, optimiser moments included
    fused.load_seed_state_dict(0, state)
    np.testing.assert_allclose(_params(singles[0]).numpy(), _params(singles[1]).numpy())
    m0 = fused.critic_opt.seed_state_dict(0)["state"][0]["exp_avg"]
    m1 = fused.critic_opt.seed_state_dict(1)["state"][0]["exp_avg"]
    np.testing.assert_allclose(m0.numpy(), m1.numpy())
    assert m0.abs().sum() > 0
