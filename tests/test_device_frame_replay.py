"""Atari's frame-deduplicated replay mirrored on the learner's device (replay/device_frames.py):
stacks, overwritten-frame flags and checkpoints equal the host FrameReplay's."""
import numpy as np
import pytest
import torch

from discor_platform.replay.device_frames import DeviceFrameReplay
from discor_platform.replay.frames import FrameReplay
from discor_platform.replay.nstep import NStepAdder
from test_device_replay import CPU, _observe, _pair, _per_pair
from test_replay_frames import K as FK, H as FH, _streams


def _frame_pair(capacity=60, frame_slack=0.5, n_step=3, n_envs=2, steps=200, max_len=25, seed=0):
    """A host FrameReplay and a mirrored one fed the same n-step transitions of random
    Atari-like frame streams (zero-padded resets, several envs), with the ring wrapping."""
    host = FrameReplay(capacity, (FK, FH, FH), (), np.int64, frame_slack)
    dev = DeviceFrameReplay(FrameReplay(capacity, (FK, FH, FH), (), np.int64, frame_slack), CPU, seed=1)
    rng, adder = np.random.default_rng(seed), NStepAdder(n_step, 0.9, n_envs)
    for i, obs, a, r, nxt, term, trunc in _streams(rng, n_envs, steps, max_len):
        out = adder.push(i, obs, a, r, nxt, term, trunc)
        if out is not None:
            assert (dev.add(*out) == host.add(*out)).all()
        if term or trunc:
            adder.reset(i)
    return host, dev


def test_device_frame_stacks_equal_the_host_stacks():
    host, dev = _frame_pair()
    assert host.next_frame > host.n_frames  # the frame ring has wrapped
    idx = np.arange(host.size)
    a, b = host.get(idx, CPU), dev.get(torch.as_tensor(idx))
    assert list(a) == list(b)
    for key in a:
        assert a[key].dtype == b[key].dtype and torch.equal(a[key], b[key]), key
    assert (a["obs"] == 0).any()  # zero padding frames included
    drawn = dev.sample_uniform(None, 4000)
    assert drawn.min() >= 0 and drawn.max() < host.size
    dev.check()  # nothing stale


def test_device_frame_replay_flags_an_overwritten_frame_at_its_checkpoint():
    # Episodes of 1-2 steps with no slack: frames are overwritten while still referenced.
    host, dev = _frame_pair(capacity=40, frame_slack=0.0, n_step=1, n_envs=1, steps=400, max_len=2)
    idx = np.arange(host.size)
    with pytest.raises(RuntimeError, match="overwritten while still referenced"):
        host.get(idx, CPU)
    dev.get(torch.as_tensor(idx))  # no host read per update: the flag waits for the checkpoint
    with pytest.raises(RuntimeError, match="overwritten while still referenced"):
        dev.state_dict()


def test_frame_replay_checkpoints_load_across_host_and_device():
    host, dev = _frame_pair(seed=3)
    dev.sample_uniform(None, 7)
    state = dev.state_dict()
    again = DeviceFrameReplay(FrameReplay(60, (FK, FH, FH), (), np.int64, 0.5), CPU, seed=99)
    again.load_state_dict(state)
    assert torch.equal(again.sample_uniform(None, 32), dev.sample_uniform(None, 32))  # the generator resumed
    idx = torch.arange(host.size)
    for key, v in again.get(idx).items():
        assert torch.equal(v, host.get(idx.numpy(), CPU)[key]), key
    plain = FrameReplay(60, (FK, FH, FH), (), np.int64, 0.5)
    plain.load_state_dict(state)  # a host buffer reads the device run's checkpoint
    from_host = DeviceFrameReplay(FrameReplay(60, (FK, FH, FH), (), np.int64, 0.5), CPU, seed=5)
    from_host.load_state_dict(host.state_dict())  # and the device one a host run's
    for key, v in from_host.get(idx).items():
        assert torch.equal(v, plain.get(idx.numpy(), CPU)[key]), key


def test_device_draws_sum_no_floats_so_cuda_deterministic_mode_can_run_them(monkeypatch):
    """CUDA's deterministic mode refuses a floating-point cumsum (no deterministic kernel): the
    draw's prefix sums are exact int64 sums, the same leaves as the sum tree's."""
    host, dev = _per_pair(capacity=100)
    for per in (host, dev):
        per.on_add(np.arange(70))
    td = np.random.default_rng(6).exponential(size=(2, 70)) * 1e3
    _observe(host, np.arange(70), td)
    _observe(dev, torch.as_tensor(np.arange(70)), td)
    cumsum = torch.cumsum

    def integer_only(x, *a, **kw):
        if x.is_floating_point():
            raise RuntimeError("cumsum_cuda_kernel does not have a deterministic implementation")
        return cumsum(x, *a, **kw)

    monkeypatch.setattr(torch, "cumsum", integer_only)
    _, replay = _pair(capacity=100)
    state = replay.generator.get_state()
    drawn = dev.sample(replay, 32, None, 0)
    u = torch.rand(32, generator=torch.Generator().set_state(state), dtype=torch.float64).numpy()
    assert drawn.tolist() == np.minimum(host.tree.find(host.tree.total * (np.arange(32) + u) / 32), 69).tolist()
    q = dev.fixed_point()
    assert q.dtype == torch.int64 and int(q.sum()) < 2 ** 61 and int(q.min()) > 0
    # the fixed point keeps the priorities' ratios to ~2^-50 of the total
    np.testing.assert_allclose(q.double().numpy() / float(q.sum()), host.tree.leaves(70) / host.tree.total, rtol=1e-9)


def test_a_resumed_frame_mirror_copies_in_chunks_and_equals_the_host(monkeypatch):
    """Resuming mirrors every frame: in copies of MIRROR_CHUNK frames or rows at most, not one
    copy of all of them (7.5 GB of host and 7.5 GB of device scratch per seed for a 1M-frame
    Atari replay)."""
    from discor_platform.replay import device
    from discor_platform.replay.staging import Staging

    host, _ = _frame_pair(seed=3)
    monkeypatch.setattr(device, "MIRROR_CHUNK", 7)
    sizes, flush = [], Staging.flush

    def spy(self):
        sizes.append(self.rows)
        return flush(self)

    resumed = DeviceFrameReplay(FrameReplay(60, (FK, FH, FH), (), np.int64, 0.5), CPU, seed=5)
    monkeypatch.setattr(Staging, "flush", spy)
    resumed.load_state_dict(host.state_dict())
    monkeypatch.setattr(Staging, "flush", flush)
    assert sizes and max(sizes) <= 7 < host.n_frames and sum(sizes) >= host.size  # every copy a chunk
    idx = torch.arange(host.size)
    for key, v in resumed.get(idx).items():
        assert torch.equal(v, host.get(idx.numpy(), CPU)[key]), key
