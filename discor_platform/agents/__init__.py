"""Agents: networks, ``act(obs, deterministic, step)`` and ``update(batch, weights, proposal) -> info``.

``info`` holds scalar metrics plus per-sample ``td_error`` [n_critics, B], ``q`` (the
predictions before the update) [n_critics, B] and ``target`` [B]. For DisCor an agent also
offers ``make_error_model()``, ``propose_next_actions(next_obs, shared) -> (actions, proposal)``
(the proposal, or None, comes back to ``update`` in the same step),
``update_error_target(target, online)``, ``n_critics``, ``gamma`` and ``q_lr``."""
from __future__ import annotations


def make_agent(cfg, spec, device, trainer_cfg, mdp=None, precision: str = "fp32", compile_: bool = False):
    """The agent its schema names (config/algo_schema.py's ``agent_class``), built by its ``build``."""
    from hydra.utils import get_class
    from omegaconf import OmegaConf

    cls = get_class(OmegaConf.get_type(cfg).agent_class)
    return cls.build(cfg, spec, device, trainer_cfg=trainer_cfg, mdp=mdp, precision=precision, compile_=compile_)
