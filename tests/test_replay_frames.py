"""Frame-deduplicated replay (Atari): the stacks it returns are exactly those a naive store
of (obs, next_obs) returns, across episode boundaries, n-step transitions, several envs and
the ring buffer's wrap-around; its memory per transition is measured."""
import numpy as np
import pytest
import torch

from discor_platform.replay.frames import FrameReplay
from discor_platform.replay.nstep import NStepAdder
from discor_platform.replay.ring import ReplayBuffer

K, H = 4, 6  # small frames keep the test fast; the code is shape-agnostic


def _streams(rng, n_envs, steps, max_len):
    """Random frame stacks as an Atari env produces them: zero-padded at reset, newest last,
    the oldest frame dropped at each step; episodes end by termination or truncation."""
    stacks = [np.zeros((K, H, H), np.uint8) for _ in range(n_envs)]
    lengths = [0] * n_envs
    for i in range(n_envs):
        stacks[i][-1] = rng.integers(1, 255, (H, H))
    for _ in range(steps):
        for i in range(n_envs):
            frame = rng.integers(1, 255, (H, H)).astype(np.uint8)
            nxt = np.concatenate([stacks[i][1:], frame[None]])
            lengths[i] += 1
            end = rng.random() < 1.0 / max_len or lengths[i] >= max_len
            terminated, truncated = end and rng.random() < 0.5, end
            yield i, stacks[i], int(rng.integers(6)), float(rng.normal()), nxt, terminated, truncated
            if end:  # the env resets: a fresh zero-padded stack
                stacks[i], lengths[i] = np.zeros((K, H, H), np.uint8), 0
                stacks[i][-1] = rng.integers(1, 255, (H, H))
            else:
                stacks[i] = nxt


@pytest.mark.parametrize("n_step,n_envs", [(1, 1), (3, 2)])
def test_stacks_equal_a_naive_store_through_episodes_and_wraparound(n_step, n_envs):
    rng = np.random.default_rng(n_step)
    capacity = 60
    frames = FrameReplay(capacity, (K, H, H), (), np.int64, frame_slack=0.5)
    naive = ReplayBuffer(capacity, (K, H, H), (), np.int64, np.uint8)
    adder = NStepAdder(n_step, 0.9, n_envs)
    added = 0
    for i, obs, a, r, nxt, term, trunc in _streams(rng, n_envs, steps=200, max_len=25):
        out = adder.push(i, obs, a, r, nxt, term, trunc)
        if out is not None:
            assert (frames.add(*out) == naive.add(*out)).all()
            added += len(out[0])
            if frames.size >= 8:  # compare a random batch as the trainer would draw it
                idx = rng.integers(0, frames.size, 16)
                a_, b_ = frames.get(idx, torch.device("cpu")), naive.get(idx, torch.device("cpu"))
                for key in ReplayBuffer.FIELDS:
                    assert torch.equal(a_[key], b_[key]), key
        if term or trunc:
            adder.reset(i)
    assert added > 3 * capacity  # wrapped around several times
    everything = np.arange(capacity)
    a_, b_ = frames.get(everything, torch.device("cpu")), naive.get(everything, torch.device("cpu"))
    for key in ReplayBuffer.FIELDS:
        assert torch.equal(a_[key], b_[key]), key


def test_checkpoint_round_trip_returns_the_same_stacks_and_keeps_deduplicating():
    rng = np.random.default_rng(7)
    a = FrameReplay(40, (K, H, H), (), np.int64)
    gen = _streams(rng, 1, steps=150, max_len=30)
    for _, obs, act, r, nxt, term, trunc in gen:
        a.add(obs[None], np.array([act]), np.array([r], np.float32), nxt[None], np.array([term], np.float32),
              np.array([0.99], np.float32))
        if a.next_frame > 70:
            break
    b = FrameReplay(40, (K, H, H), (), np.int64)
    b.load_state_dict(a.state_dict())
    for _, obs, act, r, nxt, term, trunc in list(gen)[:30]:  # the same future for both
        batch = (obs[None], np.array([act]), np.array([r], np.float32), nxt[None], np.array([term], np.float32),
                 np.array([0.99], np.float32))
        a.add(*batch), b.add(*batch)
    assert a.next_frame == b.next_frame  # the content index was rebuilt: the same frame ids
    idx = np.arange(40)
    for key in ReplayBuffer.FIELDS:
        assert torch.equal(a.get(idx, "cpu")[key], b.get(idx, "cpu")[key])


def test_a_frame_overwritten_while_referenced_raises_instead_of_returning_a_wrong_stack():
    # One-step episodes with fresh frames need 2 frames per transition: more than the ring holds.
    replay = FrameReplay(20, (K, H, H), (), np.int64, frame_slack=0.0)
    rng = np.random.default_rng(0)
    for _ in range(20):
        obs = np.zeros((1, K, H, H), np.uint8)
        obs[0, -1] = rng.integers(1, 255, (H, H))
        nxt = np.concatenate([obs[:, 1:], rng.integers(1, 255, (1, 1, H, H)).astype(np.uint8)], axis=1)
        replay.add(obs, np.zeros(1, np.int64), np.zeros(1, np.float32), nxt, np.ones(1, np.float32),
                   np.ones(1, np.float32))
    with pytest.raises(RuntimeError, match="frame_slack"):
        replay.get(np.arange(20), "cpu")


def test_memory_per_transition_fits_a_million_in_8_gb():
    capacity = 20_000
    frames = FrameReplay(capacity, (4, 84, 84), (), np.int64)
    naive = ReplayBuffer(capacity, (4, 84, 84), (), np.int64, np.uint8)
    naive_bytes = sum(getattr(naive, k).nbytes for k in ReplayBuffer.FIELDS)
    per_transition = frames.memory_bytes() / capacity
    # one 84x84 frame (7056 B) and its slot's owner id (8 B) x (1 + slack 1/16), plus the
    # 2 x 4 frame ids (int64), the action (int64) and reward, terminal, discount (float32)
    assert per_transition == pytest.approx((7056 + 8) * 17 / 16 + 8 * 8 + 8 + 12, rel=1e-4)
    assert per_transition * 1_000_000 < 8e9
    assert naive_bytes / capacity > 7 * per_transition  # 2 x 4 frames per transition: 7.44x
