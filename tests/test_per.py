"""PER: sum tree sampling frequencies, repeated indices, exact IS weights, beta annealing,
priorities from twin critics, checkpoint round trip."""
import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from discor_platform.config.schema import PERConfig
from discor_platform.weighting.per import PER
from discor_platform.weighting.sum_tree import SumTree


def test_sum_tree_sampling_matches_priorities():
    tree = SumTree(10)  # not a power of two: padded leaves must never be drawn
    p = np.array([1.0, 2.0, 3.0, 4.0, 0.5, 0.0, 6.0])
    tree.set(np.arange(7), p)
    rng = np.random.default_rng(0)
    draws = np.concatenate([tree.sample(64, rng, size=7) for _ in range(4000)])
    freq = np.bincount(draws, minlength=7) / len(draws)
    expected = p / p.sum()
    assert freq[5] == 0 and draws.max() < 7
    # 256k draws: the standard error of each frequency is below 0.001
    np.testing.assert_allclose(freq, expected, atol=0.004)


def test_repeated_indices_last_write_wins_and_sums_stay_exact():
    tree = SumTree(8)
    tree.set(np.arange(8), np.ones(8))
    tree.set(np.array([1, 1, 2, 1]), np.array([5.0, 7.0, 3.0, 9.0]))
    assert tree.get(np.array([1, 2])).tolist() == [9.0, 3.0]
    assert tree.total == pytest.approx(6 + 9 + 3)
    # prefix sums: leaf 0 [0,1), leaf 1 [1,10), leaf 2 [10,13), leaf 3 [13,14)
    assert tree.find(np.array([0.5, 1.5, 12.9, 13.5])).tolist() == [0, 1, 2, 3]


def _per(**kw):
    return PER(OmegaConf.structured(PERConfig(**kw)), capacity=16, total_steps=1000)


def test_importance_weights_exact_on_a_small_example():
    per = _per(beta0=0.5, anneal_beta=False)
    per.on_add(np.arange(4))
    per.tree.set(np.arange(4), np.array([1.0, 2.0, 3.0, 4.0]))
    # P = (0.1, 0.4) for indices (0, 3); (N P)^-0.5 = (0.4^-0.5, 1.6^-0.5) = (1.581139, 0.790569)
    np.testing.assert_allclose(per.importance_weights(np.array([0, 3])), [1.0, 0.5], rtol=1e-9)
    w = per.weights(np.array([0, 3]), {"reward": torch.zeros(2)}, None)
    assert w.tolist() == pytest.approx([0.5, 0.25])  # divided by B: the loss is their mean


def test_beta_annealing():
    per = _per()
    assert [per.beta_at(s) for s in (0, 500, 1000, 5000)] == pytest.approx([0.4, 0.7, 1.0, 1.0])
    assert _per(beta_anneal_steps=100).beta_at(50) == pytest.approx(0.7)
    dopamine = _per(alpha=0.5, beta0=0.5, anneal_beta=False)
    assert dopamine.beta_at(999) == 0.5


def test_priorities_from_twin_td_errors_and_running_max_for_new_samples():
    per = _per(alpha=0.5, eps=0.0)
    per.on_add(np.arange(4))
    assert per.tree.get(np.arange(4)).tolist() == [1.0, 1.0, 1.0, 1.0]
    td = torch.tensor([[1.0, -4.0], [9.0, 0.0]])  # critic 1, critic 2 for indices (0, 2)
    per.observe(np.array([0, 2]), None, {"td_error": td}, None)
    # mean |delta| = (5, 2) -> priority sqrt: (2.236068, 1.414214)
    assert per.tree.get(np.array([0, 2])).tolist() == pytest.approx([5 ** 0.5, 2 ** 0.5])
    per.on_add(np.array([4]))
    assert per.tree.get(np.array([4]))[0] == pytest.approx(5 ** 0.5)  # the running max
    mx = _per(alpha=1.0, eps=0.0, critic_reduce="max")
    mx.on_add(np.arange(2))
    mx.observe(np.array([0, 1]), None, {"td_error": td}, None)
    assert mx.tree.get(np.array([0, 1])).tolist() == pytest.approx([9.0, 4.0])
    # the same index twice in a batch: the last priority wins, the sums stay consistent
    per.observe(np.array([1, 1]), None, {"td_error": torch.tensor([[4.0, 16.0], [4.0, 16.0]])}, None)
    assert per.tree.get(np.array([1]))[0] == pytest.approx(4.0)
    assert per.tree.total == pytest.approx(per.tree.get(np.arange(5)).sum())


def test_state_round_trip_reproduces_sampling():
    per = _per()
    per.on_add(np.arange(10))
    per.observe(np.arange(10), None, {"td_error": torch.arange(20.0).view(2, 10)}, None)
    per.sample(None, 4, np.random.default_rng(0), step=300)
    other = _per()
    other.load_state_dict(per.state_dict())
    assert other.tree.total == pytest.approx(per.tree.total) and other.beta == per.beta == pytest.approx(0.58)
    a = per.sample(None, 32, np.random.default_rng(1), step=400)
    b = other.sample(None, 32, np.random.default_rng(1), step=400)
    assert a.tolist() == b.tolist()
    assert other.max_priority == per.max_priority and other.size == 10
