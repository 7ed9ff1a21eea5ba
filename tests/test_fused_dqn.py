"""Seeds trained together for the DQN agents: K single-seed DQNs (MLP or Nature-CNN Q
networks; uniform or DisCor) fused into one make, update by update, the updates the K agents
make on their own on the same batches; a seed's state is a single run's; and a fused run of
two seeds resumes exactly after a SIGKILL."""
import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from conftest import TINY, stack_batches
from discor_platform.agents.dqn import DQN
from discor_platform.config.schema import DisCorConfig, DQNConfig
from discor_platform.envs import EnvSpec
from discor_platform.protocols import Weighed
from discor_platform.weighting.discor import DisCor
from test_fused_seeds_cli import killed_pair_resumes_exactly

CPU = torch.device("cpu")
SPECS = {"mlp": EnvSpec((5,), "discrete", 3, None, None, ["t"], False, 100),
         "cnn": EnvSpec((4, 84, 84), "discrete", 3, None, None, ["t"], False, 100)}


def _agents(K, spec, optimizer, **kw):
    cfg = OmegaConf.structured(DQNConfig(hidden_sizes=[16, 16], optimizer=optimizer, target_update_period=2,
                                         double=True, **kw))
    agents = []
    for k in range(K):
        torch.manual_seed(100 + k)  # as a single run seeds itself before building the agent
        agents.append(DQN(cfg, spec, CPU))
    return agents


def _batch(rng, spec, B=16):
    shape = (B, *spec.obs_shape)
    if len(spec.obs_shape) == 3:
        obs, next_obs = (torch.tensor(rng.integers(0, 256, shape), dtype=torch.uint8) for _ in range(2))
    else:
        obs, next_obs = (torch.tensor(rng.normal(size=shape), dtype=torch.float32) for _ in range(2))
    return {"obs": obs, "action": torch.tensor(rng.integers(0, 3, B)),
            "reward": torch.tensor(rng.normal(size=B)).float(), "next_obs": next_obs,
            "terminated": torch.tensor(rng.random(B) < 0.2).float(), "discount": torch.full((B,), 0.99)}


def _params(*modules):
    return torch.cat([p.detach().reshape(-1) for m in modules for p in m.parameters()])


@pytest.mark.parametrize("net,optimizer,weighting", [("mlp", "rmsprop", "uniform"), ("mlp", "adam", "discor"),
                                                     ("cnn", "adam", "uniform"), ("cnn", "rmsprop", "discor")])
def test_fused_dqn_updates_equal_the_single_seed_updates(net, optimizer, weighting):
    K, B, steps, spec = 3, 16, 5, SPECS[net]  # 5 updates: the targets are copied at 2 and 4
    singles, reference = _agents(K, spec, optimizer), _agents(K, spec, optimizer)
    if weighting == "discor":
        dcfg = OmegaConf.structured(DisCorConfig(uniform_warmup_updates=1))

        def make_discor(agents):
            out = []
            for k, a in enumerate(agents):
                torch.manual_seed(200 + k)
                out.append(DisCor(dcfg, a, CPU))
            return out
        ref_discor, singles_discor = make_discor(reference), make_discor(singles)
    fused = DQN.fuse(singles)
    if weighting == "discor":
        fused_discor = DisCor.fuse(singles_discor, fused)
    rng = np.random.default_rng(0)
    for _ in range(steps):
        batches = [_batch(rng, spec, B) for _ in range(K)]
        for k in range(K):  # the unfused route, seed by seed
            w = Weighed.of(ref_discor[k].weights(None, batches[k], reference[k]) if weighting == "discor"
                           else torch.full((B,), 1 / B))
            info = reference[k].update(batches[k], w.weights, w.proposal)
            if weighting == "discor":
                ref_discor[k].observe(None, batches[k], info, reference[k], w.carry)
        stacked = stack_batches(batches)  # the fused route, all seeds at once
        w = Weighed.of(fused_discor.weights(None, stacked, fused) if weighting == "discor"
                       else torch.full((K, B), 1 / B))
        info = fused.update(stacked, w.weights, w.proposal)
        if weighting == "discor":
            assert fused_discor.observe(None, stacked, info, fused, w.carry)["discor_tau1"].shape == (K,)
        assert info["q_loss"].shape == (K,) and info["td_error"].shape == (K, 1, B)
    for k in range(K):
        got, want = _params(singles[k].q, singles[k].q_target), _params(reference[k].q, reference[k].q_target)
        np.testing.assert_allclose(got.numpy(), want.numpy(), rtol=1e-4, atol=1e-5)
        assert not torch.equal(_params(singles[k].q), _params(singles[(k + 1) % K].q))
        if weighting == "discor":
            np.testing.assert_allclose(_params(singles_discor[k].error_model).numpy(),
                                       _params(ref_discor[k].error_model).numpy(), rtol=1e-4, atol=1e-5)
            np.testing.assert_allclose(fused_discor.tau[k].numpy(), ref_discor[k].tau.numpy(), rtol=1e-4)


def test_a_fused_dqn_seed_state_is_a_single_runs():
    spec = SPECS["mlp"]
    singles = _agents(2, spec, "rmsprop")
    fused = DQN.fuse(singles)
    rng = np.random.default_rng(1)
    for _ in range(3):
        fused.update(stack_batches([_batch(rng, spec) for _ in range(2)]), torch.full((2, 16), 1 / 16))
    assert [a.updates for a in singles] == [3, 3]  # a seed's own agent reads as its single run
    state = fused.seed_state_dict(1)
    lone = _agents(1, spec, "rmsprop")[0]
    lone.load_state_dict(state)  # a single run reads a fused seed's checkpoint
    assert lone.updates == 3
    np.testing.assert_allclose(_params(lone.q, lone.q_target).numpy(),
                               _params(singles[1].q, singles[1].q_target).numpy())
    fused.load_seed_state_dict(0, state)  # and a fused run reads it into another seed's slot
    np.testing.assert_allclose(_params(singles[0].q).numpy(), _params(singles[1].q).numpy())
    avg = [fused.opt.seed_state_dict(k)["state"][0]["square_avg"] for k in (0, 1)]
    np.testing.assert_allclose(avg[0].numpy(), avg[1].numpy())
    assert avg[0].abs().sum() > 0


# 3600 steps leave ~10 s after the first checkpoint: at 1200 a loaded CI machine once finished
# the run inside the test's random delay before the kill.
DQN_SEEDS_ARGS = TINY + ["env=cartpole", "algo=discor_dqn", "trainer.total_steps=3600", "trainer.eval_every=1200",
                         "trainer.checkpoint_every=100", "trainer.warmup_steps=100", "trainer.updates_per_step=0.5",
                         "trainer.eval_episodes=2", "algo.target_update_period=50", "algo.n_step=3",
                         "env.num_envs=2", "seeds=2", "seed=21"]


def test_dqn_seeds_killed_at_a_random_point_resume_exactly(tmp_path):
    killed_pair_resumes_exactly(tmp_path, DQN_SEEDS_ARGS, ["seed21", "seed22"], "q")


@pytest.mark.parametrize("net", ["mlp", "cnn"])
def test_fused_dqn_acting_equals_each_seeds_own_greedy_policy(net):
    """K seeds act in one stacked forward: greedy actions are each seed's argmax_a Q(s, a),
    and with epsilon = 1 every action is a uniform draw of the right shape."""
    K, n, spec = 3, 4, SPECS[net]
    singles = _agents(K, spec, "adam", eval_eps=0.0)  # purely greedy evaluation
    fused = DQN.fuse(singles)
    rng = np.random.default_rng(5)
    shape = (K, n, *spec.obs_shape)
    obs = rng.integers(0, 256, shape).astype(np.uint8) if net == "cnn" else rng.normal(size=shape).astype(np.float32)
    greedy = fused.act(obs, deterministic=True)
    assert greedy.shape == (K, n)
    with torch.no_grad():
        for k in range(K):
            q = singles[k].q(torch.as_tensor(obs[k]))
            np.testing.assert_array_equal(greedy[k], q.argmax(1).numpy())
            np.testing.assert_array_equal(singles[k].act(obs[k], deterministic=True), greedy[k])
    explore = fused.act(obs, deterministic=False, step=0)  # the warm-up's epsilon: 1
    assert explore.shape == (K, n) and set(np.unique(explore)) <= {0, 1, 2}
