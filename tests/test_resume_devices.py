"""Resume on a CUDA learner, caught on CPU: the checkpoint holds the device's random stream and
puts it back; a checkpoint of another device kind resumes (host streams kept, the device's
restarted and said so); the pending metric window is stacked with the new metrics."""
import numpy as np
import pytest
import torch

from discor_platform import rng_state


class _FakeCuda:
    """torch.cuda's RNG functions as a machine with a GPU has them."""

    def __init__(self, monkeypatch):
        self.state, self.set_calls, self.seeds = torch.arange(16, dtype=torch.uint8), [], []
        monkeypatch.setattr(torch.cuda, "get_rng_state", lambda device=None: self.state.clone())
        monkeypatch.setattr(torch.cuda, "set_rng_state", lambda s, device=None: self.set_calls.append(s.clone()))
        monkeypatch.setattr(torch.cuda, "manual_seed_all", lambda seed: self.seeds.append(seed))


CUDA, CPU = torch.device("cuda"), torch.device("cpu")


def test_a_cuda_checkpoint_holds_the_device_stream_and_restores_it(monkeypatch):
    fake = _FakeCuda(monkeypatch)
    rng = np.random.default_rng(5)
    state = rng_state.capture(rng, CUDA)
    assert torch.equal(state["torch_cuda"], torch.arange(16, dtype=torch.uint8))
    after = rng.random()
    assert rng_state.restore(state, rng, CUDA, seed=7) is True
    assert len(fake.set_calls) == 1 and torch.equal(fake.set_calls[0], state["torch_cuda"]) and not fake.seeds
    assert rng.random() == after  # the host streams too


def test_a_checkpoint_of_another_device_kind_resumes_and_says_the_device_stream_restarts(monkeypatch, capsys):
    fake = _FakeCuda(monkeypatch)
    cpu_state = rng_state.capture(np.random.default_rng(0), CPU)
    assert "torch_cuda" not in cpu_state
    assert rng_state.restore(cpu_state, np.random.default_rng(1), CUDA, seed=7) is False
    assert fake.seeds == [7] and not fake.set_calls  # the CUDA stream starts from the seed
    assert "resumed a CPU checkpoint on cuda" in capsys.readouterr().err
    gpu_state = rng_state.capture(np.random.default_rng(0), CUDA)
    torch.manual_seed(3)
    expected = torch.rand(2)
    torch.manual_seed(3)
    gpu_state["torch"] = torch.get_rng_state()
    assert rng_state.restore(gpu_state, np.random.default_rng(1), CPU) is False
    assert torch.equal(torch.rand(2), expected)  # the CPU stream of the GPU run carries over
    assert "resumed a CUDA checkpoint on cpu" in capsys.readouterr().err


def test_the_pending_metric_window_is_stacked_with_the_resumed_runs_metrics_wherever_they_are():
    from discor_platform.loop import window

    saved = torch.stack([torch.tensor(1.0), torch.tensor(2.0)])  # as torch.load(map_location="cpu")
    resumed = list(saved.unbind(0))
    assert window(resumed + [torch.empty((), device="meta")]).device.type == "meta"  # a GPU learner's metric
    assert window(resumed + [torch.tensor(3.0)]).tolist() == [1.0, 2.0, 3.0]  # a host-side one (PER's beside a GPU)
    with pytest.raises(RuntimeError):  # what stacking as saved gave: the first log after a GPU resume failed
        torch.stack(resumed + [torch.empty((), device="meta")])


def test_a_device_replay_resumes_from_another_device_kinds_generator_state():
    from discor_platform.replay.device import DeviceReplay
    from discor_platform.replay.ring import ReplayBuffer

    dev = DeviceReplay(ReplayBuffer(50, (3,), (2,)), CPU, seed=1)
    obs = np.zeros((10, 3), np.float32)
    dev.add(obs, np.zeros((10, 2)), np.zeros(10), obs, np.zeros(10), np.full(10, 0.99))
    state = dict(dev.state_dict(), device_generator=torch.zeros(16, dtype=torch.uint8), device_generator_kind="cuda")
    fresh = DeviceReplay(ReplayBuffer(50, (3,), (2,)), CPU, seed=1)
    fresh.load_state_dict(state)  # a CUDA generator's 16 bytes do not fit a CPU generator: kept fresh, no error
    assert torch.equal(fresh.data["obs"], dev.data["obs"])
    assert torch.equal(fresh.generator.get_state(), torch.Generator().manual_seed(1).get_state())


def test_a_checkpoint_holds_a_resumed_window_beside_the_learners_new_metrics(tmp_path):
    """A second stop signal in the window a resume began (a pre-emption soon after a requeue):
    the window's first values are the checkpoint's, on the CPU, the next ones the learner's."""
    from discor_platform.inprocess import build_loop, compose_run

    loop, lanes = build_loop(compose_run(["experiment=smoke", "env=pendulum", "threads=1"]), tmp_path)
    loop = lanes[0].trainer  # the one seed's own state
    try:
        loop.start()
        loop._metrics["critic_loss"] = [torch.tensor(1.0), torch.empty((), device="meta")]
        saved = loop.state_dict()["metrics"]["critic_loss"]
        assert saved.device.type == "meta" and saved.shape == (2,)
    finally:
        for lane in lanes:
            lane.close()
