"""A lower bound on the memory a run will allocate, from its configuration alone, so that a
replay or a network no machine can hold (algo.replay_size=1e12, algo.hidden_sizes=[1e11]) is
refused in one line before anything is built, instead of a MemoryError after the run began.
Every term undercounts (observations of one number, inputs and outputs of width one, on the
host only the replay rows a run can write), so a run this refuses could never have fitted."""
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


def _has_replay(cfg: DictConfig) -> bool:
    return cfg.trainer.source != "exact" and "replay_size" in cfg.algo


def replay_bytes(cfg: DictConfig, seeds: int, touched: bool) -> int:
    """A seed's replay arrays, all of them (a device's memory is committed at allocation) or
    only the rows a run can write (``touched``: a host's zero pages are committed on write)."""
    a = cfg.algo
    if not _has_replay(cfg):
        return 0
    rows = min(a.replay_size, cfg.trainer.total_steps) if touched else a.replay_size
    if cfg.env.suite == "atari":  # frames (with slack) + stack ids + action, reward, flags
        row = ATARI_FRAME * (1 + a.frame_slack) + 2 * cfg.env.frame_stack * 8 + 8 + 3 * FLOAT
    else:  # observation and next observation of at least one float, an action, reward and flags
        row = (2 + 1 + 3) * FLOAT
    return int(rows * row) * seeds


def network_bytes(cfg: DictConfig, seeds: int) -> int:
    """One network's weights, gradient and one optimiser moment, and a batch's activations."""
    h = [int(x) for x in cfg.algo.hidden_sizes]
    params = h[0] + h[-1] + sum(x * y for x, y in zip(h, h[1:]))
    batch = int(cfg.algo.get("batch_size", 1))
    activation = 2 if str(cfg.get("precision", "fp32")) == "bf16" else FLOAT
    return (3 * params * FLOAT + batch * sum(h) * activation) * seeds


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


def estimate(cfg: DictConfig, learner: str, seeds: Optional[int] = None) -> Dict[str, int]:
    """Lower bounds in bytes on ``host`` and, for ``learner="cuda"``, ``gpu`` memory, and
    ``array``: the replay's reward array, one float per row, allocated whole at once (numpy
    cannot allocate an array larger than the memory it may commit). ``seeds``: the seeds
    trained (default: all of cfg.seeds)."""
    seeds = _seeds(cfg) if seeds is None else seeds
    host_replay, nets = replay_bytes(cfg, seeds, touched=True), network_bytes(cfg, seeds)
    array = int(cfg.algo.replay_size) * FLOAT if _has_replay(cfg) else 0
    if learner == "cpu":
        return {"host": host_replay + nets, "gpu": 0, "array": array}
    if replay_on_learner(cfg):
        return {"host": 0, "gpu": nets + replay_bytes(cfg, seeds, touched=False), "array": 0}
    return {"host": host_replay, "gpu": nets, "array": array}


def _gib(n: float) -> str:
    return f"{n / 2 ** 30:,.1f} GiB"


def check_memory(cfg: DictConfig, learner: str, gpu_memory: Optional[int] = None, seeds: Optional[int] = None) -> None:
    """``learner``: cpu, or cuda (its networks on the GPU, whose size ``gpu_memory`` is known
    only on the node that trains); the host is this machine."""
    seeds = _seeds(cfg) if seeds is None else seeds
    need = estimate(cfg, learner, seeds)
    what = (f"algo.replay_size={cfg.algo.get('replay_size', 0)}, algo.hidden_sizes={list(cfg.algo.hidden_sizes)}, "
            f"algo.batch_size={cfg.algo.get('batch_size', '-')}, {seeds} seed(s)")
    host = host_memory()
    for key, where, have in (("host", "this machine's memory", host), ("array", "this machine's memory", host),
                             ("gpu", "the GPU's memory", gpu_memory)):
        if have and need[key] > have:
            one = " for one array (the replay's rewards)" if key == "array" else ""
            raise ConfigError(f"{what} needs at least {_gib(need[key])}{one}, more than {where} ({_gib(have)}); "
                              "choose a smaller replay_size, hidden_sizes or batch_size")
