"""Training distributions. Protocol: ``sample(replay, batch_size, rng) -> indices``,
``weights(batch, agent) -> [B] or [n_critics, B]`` (summing to 1 over the batch),
``observe(indices, agent_info)`` after each learning step, ``state_dict``/``load_state_dict``."""
from __future__ import annotations


def make_weighting(cfg):
    if cfg.name == "uniform":
        from discor_platform.weighting.uniform import Uniform

        return Uniform(cfg)
    raise ValueError(f"unknown weighting {cfg.name!r}")  # unreachable after config validation
