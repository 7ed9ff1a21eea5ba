"""A lower bound on the memory a run will allocate, from its configuration alone, so that a
replay or a network no machine can hold (algo.replay_size=1e12, algo.hidden_sizes=[1e11]) is
refused in one line before anything is built, instead of a MemoryError after the run began.
Every term undercounts (observations of one number, inputs and outputs of width one), so a
run this refuses could never have fitted."""
from __future__ import annotations

import os
from typing import Dict, Optional

from omegaconf import DictConfig

from discor_platform.config.errors import ConfigError

FLOAT = 4
ATARI_FRAME = 84 * 84  # one uint8 frame, stored once per transition (replay/frames.py)


def _seeds(cfg: DictConfig) -> int:
    seeds = cfg.seeds
    return len(seeds) if not isinstance(seeds, int) else max(1, seeds)


def replay_bytes(cfg: DictConfig) -> int:
    a = cfg.algo
    if cfg.trainer.source == "exact" or "replay_size" not in a:
        return 0
    if cfg.env.suite == "atari":  # frames (with slack) + stack ids + action, reward, flags
        row = ATARI_FRAME * (1 + a.frame_slack) + 2 * cfg.env.frame_stack * 8 + 8 + 3 * FLOAT
    else:  # observation and next observation of at least one float, an action, reward and flags
        row = (2 + 1 + 3) * FLOAT
    return int(a.replay_size * row) * _seeds(cfg)


def network_bytes(cfg: DictConfig) -> int:
    """One network's weights, gradient and one optimiser moment, and a batch's activations."""
    h = [int(x) for x in cfg.algo.hidden_sizes]
    params = h[0] + h[-1] + sum(x * y for x, y in zip(h, h[1:]))
    batch = int(cfg.algo.get("batch_size", 1))
    return (3 * params + batch * sum(h)) * FLOAT * _seeds(cfg)


def replay_on_learner(cfg: DictConfig) -> bool:
    """Whether the replay lives on a CUDA learner's memory rather than the host's (lane.py's rule)."""
    from discor_platform.config.validate import device_replay_unsupported

    if str(cfg.device) == "cpu" or cfg.replay_device == "host":
        return False
    if cfg.replay_device == "device":
        return True
    return device_replay_unsupported(cfg) is None and cfg.env.suite != "atari"


def host_memory() -> int:
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def estimate(cfg: DictConfig, learner: str) -> Dict[str, int]:
    """Lower bounds in bytes on ``host`` and, for ``learner="cuda"``, ``gpu`` memory."""
    replay, nets = replay_bytes(cfg), network_bytes(cfg)
    if learner == "cpu":
        return {"host": replay + nets, "gpu": 0}
    on_gpu = replay_on_learner(cfg)
    return {"host": 0 if on_gpu else replay, "gpu": nets + (replay if on_gpu else 0)}


def _gib(n: float) -> str:
    return f"{n / 2 ** 30:,.1f} GiB"


def check_memory(cfg: DictConfig, learner: str, gpu_memory: Optional[int] = None) -> None:
    """``learner``: cpu, or cuda (its networks on the GPU, whose size ``gpu_memory`` is known
    only on the node that trains); the host is this machine."""
    need = estimate(cfg, learner)
    what = (f"algo.replay_size={cfg.algo.get('replay_size', 0)}, algo.hidden_sizes={list(cfg.algo.hidden_sizes)}, "
            f"algo.batch_size={cfg.algo.get('batch_size', '-')}, {_seeds(cfg)} seed(s)")
    for where, have in (("this machine's memory", host_memory()), ("the GPU's memory", gpu_memory)):
        key = "host" if where.startswith("this") else "gpu"
        if have and need[key] > have:
            raise ConfigError(f"{what} needs at least {_gib(need[key])}, more than {where} ({_gib(have)}); "
                              "choose a smaller replay_size, hidden_sizes or batch_size")
