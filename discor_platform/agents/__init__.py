"""Agents: networks, ``act()`` and ``update(batch, weights) -> info``."""
from __future__ import annotations


def make_agent(cfg, spec, device):
    if cfg.name == "sac":
        from discor_platform.agents.sac import SAC

        return SAC(cfg, spec, device)
    raise ValueError(f"unknown agent {cfg.name!r}")  # unreachable after config validation
