"""Replay sampled on the learner's device (replay_device=device): the same transitions, the
same distributions as the host buffer and host PER (checked against the sum tree and by
counting draws), checkpoints interchangeable with the host's, and a learning step that
reads nothing back from the device. Run here on the CPU device: the code a GPU runs."""
import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from discor_platform.online_loop import OnlineLoop
from discor_platform.__main__ import config_dir
from discor_platform.config.schema import PERConfig, register
from discor_platform.config.errors import ConfigError
from discor_platform.config.precheck import precheck
from discor_platform.config.validate import validate
from discor_platform.logging.metadata import RunInfo
from discor_platform.replay.device import DeviceReplay
from discor_platform.replay.ring import ReplayBuffer
from discor_platform.weighting.per import PER, DevicePER
from discor_platform.replay.device_frames import DeviceFrameReplay

CPU = torch.device("cpu")
register()


def _fill(buf, n, rng, obs_dim=3, tasks=0):
    obs = rng.normal(size=(n, obs_dim)).astype(np.float32)
    if tasks:
        obs[:, -tasks:] = np.eye(tasks)[rng.integers(0, tasks, n)]
    return buf.add(obs, rng.uniform(-1, 1, (n, 2)), rng.normal(size=n), obs + 1, (rng.random(n) < 0.1) * 1.0,
                   np.full(n, 0.99))


def _pair(capacity=50, **kw):
    host, mirrored = ReplayBuffer(capacity, (3,), (2,), **kw), ReplayBuffer(capacity, (3,), (2,), **kw)
    return host, DeviceReplay(mirrored, CPU, seed=1)


def test_batches_gathered_on_the_device_equal_the_host_batches():
    host, dev = _pair()
    rng_a, rng_b = np.random.default_rng(0), np.random.default_rng(0)
    for n in (30, 30, 7):  # wraps around the ring
        assert np.array_equal(_fill(host, n, rng_a), _fill(dev, n, rng_b))
    idx = np.array([0, 5, 49, 5, 13])
    a, b = host.get(idx, CPU), dev.get(torch.as_tensor(idx))
    for k in ReplayBuffer.FIELDS:
        assert a[k].dtype == b[k].dtype and torch.equal(a[k], b[k]), k


def test_uniform_draws_cover_the_stored_transitions_evenly():
    _, dev = _pair(capacity=100)
    _fill(dev, 20, np.random.default_rng(0))
    idx = torch.cat([dev.sample_uniform(None, 256) for _ in range(400)])
    counts = torch.bincount(idx, minlength=100)
    assert counts[20:].sum() == 0  # only stored rows
    expected = len(idx) / 20
    assert (counts[:20] - expected).abs().max() < 0.1 * expected  # 5120 per row: 4.4 sd


def test_per_task_rings_on_the_device_follow_the_host_rules():
    _, dev = _pair(capacity=90, n_tasks=3, task_balanced=True)
    rng = np.random.default_rng(2)
    obs = rng.normal(size=(40, 3)).astype(np.float32)
    obs[:, -3:] = 0
    obs[:30, -3] = 1  # task 0: 30 transitions; task 2: 10; task 1: none
    obs[30:, -1] = 1
    dev.add(obs, rng.uniform(-1, 1, (40, 2)), rng.normal(size=40), obs, np.zeros(40), np.full(40, 0.99))
    for _ in range(50):
        idx = dev.sample_uniform(None, 31)
        task = idx // dev.segment
        # 31 over 2 filled tasks: 15 each and one more to a task drawn at random
        assert sorted(torch.bincount(task, minlength=3).tolist()) in ([0, 15, 16],)
        assert torch.all((idx % dev.segment) < torch.as_tensor(dev.seg_size)[task])
    dev.host.task_balanced = False  # uniform over all 40 stored: task 0 three times as often
    task = torch.cat([dev.sample_uniform(None, 256) for _ in range(200)]) // dev.segment
    share = (task == 0).float().mean().item()
    assert abs(share - 0.75) < 0.02 and not (task == 1).any()


def test_device_generator_state_is_checkpointed():
    _, dev = _pair()
    _fill(dev, 40, np.random.default_rng(0))
    dev.sample_uniform(None, 8)
    state = dev.state_dict()
    after = dev.sample_uniform(None, 8)
    _, fresh = _pair()
    fresh.host, fresh.generator = ReplayBuffer(50, (3,), (2,)), torch.Generator().manual_seed(99)
    fresh.load_state_dict(state)
    assert torch.equal(fresh.sample_uniform(None, 8), after)
    assert torch.equal(fresh.data["obs"], dev.data["obs"])  # the mirror rebuilt from the host rows
    host = ReplayBuffer(50, (3,), (2,))
    host.load_state_dict(state)  # a host buffer reads the mirrored run's checkpoint
    assert np.array_equal(host.obs, dev.host.obs)


def _per_pair(capacity=64, **kw):
    cfg = OmegaConf.structured(PERConfig(**kw))
    return PER(cfg, capacity, 1000), DevicePER(cfg, capacity, 1000, CPU)


def _observe(per, idx, td):
    info = {"td_error": torch.as_tensor(td, dtype=torch.float32)}
    return per.observe(idx, None, info, None)


def test_device_priorities_and_importance_weights_equal_the_sum_tree():
    host, dev = _per_pair()
    for per in (host, dev):
        per.on_add(np.arange(40))
    rng = np.random.default_rng(3)
    idx = np.array([3, 7, 7, 12, 39, 3, 0, 21])  # repeats: the last write wins
    td = rng.normal(size=(2, len(idx)))
    _observe(host, idx, td)
    _observe(dev, torch.as_tensor(idx), td)
    np.testing.assert_allclose(dev.priority[:40].numpy(), host.tree.leaves(40), rtol=1e-12)
    assert float(dev.max_priority) == pytest.approx(host.max_priority, rel=1e-12)
    for per in (host, dev):
        per.on_add(np.arange(40, 48))  # new transitions at the running max
        per.beta = 0.6
    # read through the checkpoint: the new rows' priorities reach the device with the rows' copy
    np.testing.assert_allclose(dev.state_dict()["leaves"].numpy(), host.tree.leaves(48), rtol=1e-12)
    q = np.array([0, 7, 44, 12])
    np.testing.assert_allclose(dev.importance_weights(torch.as_tensor(q)).numpy(), host.importance_weights(q),
                               rtol=1e-10)
    w = dev.weights(torch.as_tensor(q), None, None)
    assert w.dtype == torch.float32 and w.max().item() == pytest.approx(1 / len(q))


def test_device_draws_find_the_same_leaves_as_the_sum_tree():
    """The same stratified masses through the prefix sums and through SumTree.find."""
    host, dev = _per_pair(capacity=100)
    for per in (host, dev):
        per.on_add(np.arange(70))
    idx = np.arange(70)
    td = np.random.default_rng(4).exponential(size=(2, 70))
    _observe(host, idx, td)
    _observe(dev, torch.as_tensor(idx), td)
    _, replay = _pair(capacity=100)
    for _ in range(20):
        state = replay.generator.get_state()
        drawn = dev.sample(replay, 32, None, 0)
        u = torch.rand(32, generator=torch.Generator().set_state(state), dtype=torch.float64).numpy()
        masses = host.tree.total * (np.arange(32) + u) / 32
        assert drawn.tolist() == np.minimum(host.tree.find(masses), 69).tolist()


def test_device_draws_follow_the_priorities():
    _, dev = _per_pair(capacity=16)
    dev.on_add(np.arange(10))
    dev.flush()  # the staged max priorities written first, so the ones set below stay
    p = np.arange(1, 11, dtype=float)
    dev.priority[:10] = torch.as_tensor(p)
    _, replay = _pair()
    idx = torch.cat([dev.sample(replay, 20, None, 0) for _ in range(3000)])
    freq = torch.bincount(idx, minlength=10).double().numpy() / len(idx)
    np.testing.assert_allclose(freq, p / p.sum(), atol=0.004)  # 60k draws: sd <= 0.0017


def test_per_checkpoints_load_across_host_and_device():
    host, dev = _per_pair()
    host.on_add(np.arange(30))
    _observe(host, np.arange(0, 30, 3), np.random.default_rng(5).normal(size=(2, 10)))
    host.beta = 0.7
    dev.load_state_dict(host.state_dict())
    np.testing.assert_array_equal(dev.priority[:30].numpy(), host.tree.leaves(30))
    assert (dev.n, dev.size, dev.beta) == (30, 30, 0.7)
    back, _ = _per_pair()
    back.load_state_dict(dev.state_dict())
    np.testing.assert_array_equal(back.tree.leaves(30), host.tree.leaves(30))
    assert back.max_priority == host.max_priority and back.n == host.n


def _compose(tmp_path, overrides):
    """Composed and validated as the CLI does (a value outside an Enum's choices is refused
    at composition, worded by the pre-check)."""
    overrides = ["experiment=smoke", "threads=1", "trainer.progress_bar=false", *overrides]
    precheck(overrides, config_dir())
    with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
        cfg = compose("config", overrides=overrides)
    validate(cfg)
    return cfg


@pytest.mark.parametrize("algo, env", [("sac", "pendulum"), ("per_sac", "pendulum"), ("discor_sac", "pendulum"),
                                       ("dqn", "cartpole"), ("per_dqn", "cartpole"), ("discor_dqn", "cartpole"),
                                       ("per_dqn", "pong"), ("discor_dqn", "pong")])
def test_a_learning_step_reads_nothing_back_from_the_device(tmp_path, monkeypatch, algo, env):
    """Every way a tensor's value reaches the host raises during the learning steps."""
    from discor_platform.lane import build_lane

    if env == "pong":
        pytest.importorskip("ale_py", reason="the atari extra is not installed")
    cfg = _compose(tmp_path, [f"algo={algo}", f"env={env}", "replay_device=device", "trainer.updates_per_step=1"])
    lane = build_lane(cfg, tmp_path, RunInfo(tmp_path / "run.json"), {}, 1)
    t = lane.trainer
    assert isinstance(t.replay, DeviceFrameReplay if env == "pong" else DeviceReplay)
    t.source.start()
    while t.step <= cfg.trainer.warmup_steps + 5:
        t.collect()
    t.replay.flush()  # as OnlineLoop.advance does before the learning steps

    def host_read(*a, **k):
        raise AssertionError("a learning step read a tensor back to the host")

    for name in ("item", "cpu", "numpy", "tolist", "__float__", "__int__", "__bool__", "__index__"):
        monkeypatch.setattr(torch.Tensor, name, host_read)
    updates = t.updates
    OnlineLoop([t], fused=False)._learn(t.step - 4)  # four updates owed
    monkeypatch.undo()
    assert t.updates == updates + 4
    lane.close()


def test_device_replay_is_refused_where_the_replay_stays_on_the_host(tmp_path):
    with pytest.raises(ConfigError, match="replay_device=device: exact mode.*valid choices here: auto, host"):
        _compose(tmp_path, ["algo=fqi", "env=grid16randomobs", "trainer=exact", "replay_device=device"])
    with pytest.raises(ConfigError, match="replay_device.*valid choices: auto, host, device"):
        _compose(tmp_path, ["replay_device=gpu"])
