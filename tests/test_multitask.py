"""MT10 / MT50 pieces: observation layout, the per-task temperature (by hand), per-task
replay rings and balanced batches, per-task evaluation rows, the goals built once per run."""
import math

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from discor_platform.agents.sac import SAC
from discor_platform.config.schema import EnvConfig, SACConfig
from discor_platform.envs import EnvSpec
from discor_platform.replay.ring import ReplayBuffer

pytest.importorskip("metaworld", reason="the metaworld extra is not installed")


def _mt10_cfg(**kw):
    return OmegaConf.structured(EnvConfig(name="mt10", suite="metaworld_mt", id="MT10", num_envs=10, **kw))


@pytest.fixture(scope="module")
def mt10_envs():
    from discor_platform.envs import make_env, spec_of

    cfg = _mt10_cfg(max_episode_steps=20)
    envs = [make_env(cfg, 0, train=True, index=i) for i in range(10)]
    return cfg, envs, spec_of(cfg, envs[0])


def test_mt10_observation_is_39_plus_the_task_one_hot(mt10_envs):
    cfg, envs, spec = mt10_envs
    assert spec.obs_shape == (49,) and spec.num_tasks == 10 and len(spec.tasks) == 10
    assert spec.tasks[0] == "reach-v3" and spec.has_success
    for i, env in enumerate(envs):
        obs, _ = env.reset(seed=3)
        assert obs.shape == (49,)
        np.testing.assert_array_equal(obs[39:], np.eye(10)[i])
        again, _ = env.reset(seed=3)
        np.testing.assert_array_equal(obs, again)  # an episode is a function of its seed


def test_per_task_temperature_and_its_gradient_by_hand():
    spec = EnvSpec((6,), "continuous", 2, None, None, ["a", "b", "c"], True, 10, num_tasks=3)
    cfg = OmegaConf.structured(SACConfig(hidden_sizes=[8], init_alpha=0.5))
    agent = SAC(cfg, spec, torch.device("cpu"))
    assert agent.log_alpha.shape == (3,)
    obs = torch.zeros(4, 6)
    obs[:, 3:] = torch.eye(3)[[0, 0, 2, 2]]  # tasks 0, 0, 2, 2; task 1 absent
    with torch.no_grad():
        agent.log_alpha.copy_(torch.tensor([0.0, 1.0, -1.0]))
    alpha, log_alpha = agent._alpha(obs)
    np.testing.assert_allclose(alpha.numpy(), np.exp([0.0, 0.0, -1.0, -1.0]), rtol=1e-6)
    # alpha loss -mean_b log_alpha[task_b] (log_pi_b + target): d/dlog_alpha_t = -sum_{b in t}(log_pi_b + target)/B
    from discor_platform.agents import sac_losses

    log_pi = torch.tensor([-1.0, -3.0, 0.5, 1.5])
    sac_losses.alpha_loss(log_alpha, log_pi, agent.target_entropy).backward()
    target = -2.0
    expected = [-((-1 + target) + (-3 + target)) / 4, 0.0, -((0.5 + target) + (1.5 + target)) / 4]
    np.testing.assert_allclose(agent.log_alpha.grad.numpy(), expected, rtol=1e-6)
    single = SAC(OmegaConf.structured(SACConfig(hidden_sizes=[8], per_task_alpha=False)), spec, torch.device("cpu"))
    assert single.log_alpha.shape == ()


def _replay_with(counts, capacity=400, balanced=False):
    T = len(counts)
    replay = ReplayBuffer(capacity, (3 + T,), (1,), n_tasks=T, task_balanced=balanced)
    for t, n in enumerate(counts):
        obs = np.zeros((n, 3 + T), np.float32)
        obs[:, 3 + t] = 1.0
        obs[:, 0] = np.arange(n)  # the transition's order within its task
        replay.add(obs, np.zeros((n, 1)), np.zeros(n), obs, np.zeros(n), np.full(n, 0.99))
    return replay


def test_each_task_keeps_its_own_ring():
    replay = _replay_with([250, 30, 5, 0])  # task 0 overflows its 100 slots
    assert replay.seg_size.tolist() == [100, 30, 5, 0] and len(replay) == 135
    task = replay.task_of(replay.obs[:100])
    assert (task == 0).all() and sorted(replay.obs[:100, 0]) == list(range(150, 250))  # its newest 100
    assert sorted(replay.obs[100:130, 0]) == list(range(30))  # task 1 untouched by task 0's overflow


def test_balanced_batches_take_equal_shares_and_uniform_batches_follow_the_counts():
    rng = np.random.default_rng(0)
    balanced = _replay_with([100, 30, 5, 0], balanced=True)
    for n in (300, 301):
        idx = balanced.sample_uniform(rng, n)
        counts = np.bincount(balanced.task_of(balanced.obs[idx]), minlength=4)
        assert counts[3] == 0 and counts[:3].min() >= n // 3 and counts.sum() == n
        assert set(idx // balanced.segment * balanced.segment + 0) <= {0, 100, 200}
        assert ((idx % balanced.segment) < balanced.seg_size[idx // balanced.segment]).all()  # filled slots only
    uniform = _replay_with([100, 30, 5, 0])
    idx = uniform.sample_uniform(rng, 27_000)
    share = np.bincount(uniform.task_of(uniform.obs[idx]), minlength=4) / len(idx)
    np.testing.assert_allclose(share, [100 / 135, 30 / 135, 5 / 135, 0], atol=0.01)
    within = uniform.obs[idx[idx // 100 == 1], 0]
    assert np.bincount(within.astype(int)).min() > 0.5 * len(within) / 30  # uniform inside a task too


def test_replay_state_round_trip_with_task_rings():
    a = _replay_with([250, 30, 5, 0])
    b = ReplayBuffer(400, (7,), (1,), n_tasks=4)
    b.load_state_dict(a.state_dict())
    assert (b.seg_ptr == a.seg_ptr).all() and (b.seg_size == a.seg_size).all()
    np.testing.assert_array_equal(a.obs, b.obs)


class _Zero:
    def act(self, obs, deterministic, step=0):
        return np.zeros((len(obs), 4), np.float32)


def test_evaluation_has_one_row_per_task_and_their_mean(mt10_envs):
    from discor_platform.envs import make_env
    from discor_platform.evaluation.episodes import EpisodeEvaluator

    cfg, _, spec = mt10_envs
    ev = EpisodeEvaluator(lambda i=0: make_env(cfg, 0, train=False, index=i), spec, seed=0, episodes=2)
    rows = ev.evaluate(_Zero(), step=0)
    assert [r["task"] for r in rows] == spec.tasks + ["mean"]
    tasks = rows[:-1]
    assert rows[-1]["return_mean"] == pytest.approx(np.mean([r["return_mean"] for r in tasks]))
    assert rows[-1]["success_rate"] == pytest.approx(np.mean([r["success_rate"] for r in tasks]))
    assert ev.last_return == pytest.approx(rows[-1]["return_mean"])
    assert all(r["episodes"] == 2 and not math.isnan(r["return_mean"]) for r in rows)
    assert rows == ev.evaluate(_Zero(), step=0)  # the same episode seeds each time


def test_the_benchmark_goals_are_built_once_and_read_back_on_resume(tmp_path, monkeypatch):
    import metaworld

    from discor_platform.envs import metaworld_mt

    cfg = _mt10_cfg()
    metaworld_mt.prepare(cfg, 0, tmp_path)  # built (or from this process's memo), then written
    (cached,) = tmp_path.glob("metaworld_MT10_seed0_tasks.pkl")
    first = metaworld_mt._TASKS.pop(("MT10", 0))

    def no_rebuild(*a, **k):
        raise AssertionError("rebuilt the benchmark")

    monkeypatch.setattr(metaworld, "MT10", no_rebuild)
    metaworld_mt.prepare(cfg, 0, tmp_path)  # a resumed process: read back
    again = metaworld_mt._TASKS[("MT10", 0)]
    assert len(again) == 500 and [t.data for t in again] == [t.data for t in first]
