"""Agents: networks, ``act(obs, deterministic, step)`` and ``update(batch, weights) -> info``.

``info`` holds scalar metrics plus per-sample ``td_error`` [n_critics, B], ``q`` (the
predictions before the update) [n_critics, B] and ``target`` [B]. For DisCor an agent also
offers ``make_error_model()``, ``propose_next_actions(next_obs)``,
``update_error_target(target, online)``, ``n_critics``, ``gamma`` and ``q_lr``."""
from __future__ import annotations


def make_agent(cfg, spec, device, trainer_cfg, mdp=None, precision: str = "fp32", compile_: bool = False):
    if cfg.name == "sac":
        from discor_platform.agents.sac import SAC

        return SAC(cfg, spec, device, precision, compile_)
    if cfg.name == "dqn":
        from discor_platform.agents.dqn import DQN

        return DQN(cfg, spec, device, warmup_steps=trainer_cfg.warmup_steps, precision=precision)
    if cfg.name == "fqi":
        from discor_platform.agents.fqi import FQI

        return FQI(cfg, spec, device, mdp)
    raise ValueError(f"unknown agent {cfg.name!r}")  # unreachable after config validation
