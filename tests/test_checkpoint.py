"""Checkpoints: atomic, verified, safe to load, pruned to the last K."""
import random

import numpy as np
import torch

from discor_platform.checkpoint import Checkpointer


def _state(x):
    legacy = np.random.get_state()
    return {"w": torch.full((3,), float(x)), "rng": np.random.default_rng(x).bit_generator.state,
            "py": random.getstate(), "legacy": (legacy[0], torch.from_numpy(legacy[1].copy()), *legacy[2:]),
            "list": [torch.zeros(0, 2), torch.ones(2, 2)], "n": x}


def test_roundtrip_with_weights_only_load(tmp_path):
    ck = Checkpointer(tmp_path, keep=2)
    ck.save(10, _state(10))
    step, state = ck.load_latest()
    assert step == 10 and state["n"] == 10 and torch.equal(state["w"], torch.full((3,), 10.0))
    # numpy's 128-bit PCG64 state survives as Python ints
    assert state["rng"] == np.random.default_rng(10).bit_generator.state
    assert state["py"] == random.getstate()


def test_keeps_last_k_and_ignores_half_written(tmp_path):
    ck = Checkpointer(tmp_path, keep=2)
    for s in (1, 2, 3):
        ck.save(s, _state(s))
    assert sorted(p.name for p in tmp_path.glob("step_*")) == ["step_000000000002", "step_000000000003"]
    # A save killed mid-way: a temporary dir and a final dir without marker, both newer.
    (tmp_path / ".tmp_step_000000000009_1").mkdir()
    (tmp_path / "step_000000000008").mkdir()
    (tmp_path / "step_000000000008" / "state.pt").write_bytes(b"truncated")
    assert ck.load_latest()[0] == 3


def test_corrupt_newest_falls_back_to_previous(tmp_path):
    ck = Checkpointer(tmp_path, keep=3)
    ck.save(1, _state(1))
    path = ck.save(2, _state(2))
    data = bytearray((path / "state.pt").read_bytes())
    data[len(data) // 2] ^= 0xFF
    (path / "state.pt").write_bytes(bytes(data))
    step, state = ck.load_latest()
    assert step == 1 and state["n"] == 1


def test_nothing_to_load(tmp_path):
    assert Checkpointer(tmp_path / "none", keep=1).load_latest() is None
