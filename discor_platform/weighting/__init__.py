"""Training distributions: which transitions a learning step sees, and with what weight.

Protocol (the online trainer calls them in this order each learning step; exact-mode FQI's
distributions over the whole table have their own, in weighting/exact.py):
  ``on_add(indices)``                      after transitions enter the replay
  ``sample(replay, batch_size, rng, step) -> indices``
  ``weights(indices, batch, agent) -> [B] or [n_critics, B]``   (uniform: all 1/B), or a
        protocols.Weighed of them with the agent's next-action proposal for ``agent.update`` and
        the weighting's own carry for ``observe`` (DisCor)
  ``observe(indices, batch, agent_info, agent, carry) -> metrics``  after ``agent.update``
  ``state_dict()`` / ``load_state_dict()``  for checkpoints
"""
from __future__ import annotations

import math
from typing import Dict

import torch
from omegaconf import OmegaConf

from discor_platform.metrics import WEIGHT_STATS
from discor_platform.protocols import Weighed


def implementation(cfg, source: str):
    """The class that implements the distribution ``cfg`` under trainer.source ``source``: the
    class its yaml's ``_target_`` names (a distribution from outside the package, Hydra's
    convention), else the one its schema names (``online_class`` / ``exact_class``)."""
    from hydra.utils import get_class

    from discor_platform.config.errors import ConfigError
    from discor_platform.config.schema import WEIGHTING_SCHEMAS
    from discor_platform.config.weighting_schema import WeightingConfig

    target = cfg.get("_target_")
    if target is None:
        schema = OmegaConf.get_type(cfg)
        if not (isinstance(schema, type) and issubclass(schema, WeightingConfig)):  # read back as a plain dict
            schema = WEIGHTING_SCHEMAS.get(str(cfg.get("name")))
        target = None if schema is None else schema.online_class if source == "online" else schema.exact_class
        if target is None:
            raise ConfigError(f"algo.weighting={cfg.get('name')} has no {source}-mode class; valid choices here: "
                              + ", ".join(n for n, c in WEIGHTING_SCHEMAS.items() if source in c.sources))
    return get_class(str(target))


def make_weighting(cfg, agent, replay, total_steps: int, device, mdp=None):
    """The online loop's distribution, built by its class's ``build`` (weighting/base.py's
    ``Weighting``, whose defaults a distribution from outside the package inherits: one Python
    file and one yaml under algo/weighting/). ``mdp``: the exact model of a tabular env (None
    elsewhere). Exact-mode FQI's are weighting/exact.py's."""
    return implementation(cfg, "online").build(cfg, agent=agent, replay=replay, total_steps=total_steps,
                                               device=device, mdp=mdp)


def learning_step(weighting, agent, idx, batch):
    """One learning step of a distribution and its agent, as online_loop.py runs it: the weights
    (with what the step reuses: protocols.Weighed), the agent's update, what the distribution
    observes. -> (the update's info with the observed metrics, the weights)."""
    w = Weighed.of(weighting.weights(idx, batch, agent))
    info = agent.update(batch, w.weights, w.proposal)
    info.update(weighting.observe(idx, batch, info, agent, w.carry))
    return info, w.weights


def per_seed_update(weightings, agents, fused_agent, idx, batches, batch):
    """K seeds' own distributions (no ``fuse``) each weigh their batch and one fused agent updates
    on them all, as online_loop.py runs it; each seed then observes its own row of the info.
    -> (the update's info, the stacked weights, each seed's carry for its observe)."""
    weighed = [Weighed.of(w.weights(i, b, a)) for w, a, i, b in zip(weightings, agents, idx, batches)]
    if any(w.proposal is not None for w in weighed):  # one seed's proposal is not the fused agent's
        raise RuntimeError("a distribution weighting each seed apart cannot propose the fused agent's next actions")
    weights = torch.stack([w.weights for w in weighed])
    return fused_agent.update(batch, weights), weights, [w.carry for w in weighed]


@torch.no_grad()
def weight_stats(weights: torch.Tensor, td_error: torch.Tensor) -> Dict[str, torch.Tensor]:
    """Effective sample size as a fraction of the batch, (sum w)^2 / (B sum w^2); the
    largest weight relative to uniform (max w / mean w); the correlation across the batch
    between the weights and |TD error| (0 when the weights are constant); and the entropy
    of the normalised weights divided by log B (1 = uniform). Averaged over critics;
    td_error: [n_critics, B], weights [B] or [n_critics, B]. With K seeds trained together a
    leading seed axis on both ([K, n_critics, B], [K, B] or [K, n_critics, B]) gives each
    statistic per seed ([K]) in one pass."""
    w = weights if weights.dim() == td_error.dim() else weights.unsqueeze(-2)
    B = w.shape[-1]
    ess = w.sum(-1) ** 2 / (w.pow(2).sum(-1) * B)
    max_rel = w.max(-1).values / w.mean(-1)
    wc = w - w.mean(-1, keepdim=True)
    td = td_error.abs()
    tc = td - td.mean(-1, keepdim=True)
    denom = (wc.norm(dim=-1) * tc.norm(dim=-1)).clamp_min(1e-12)
    corr = (wc * tc).sum(-1) / denom
    p = w / w.sum(-1, keepdim=True)
    entropy = -(p * p.clamp_min(1e-30).log()).sum(-1) / max(math.log(B), 1e-12)
    return dict(zip(WEIGHT_STATS, (ess.mean(-1), max_rel.mean(-1), corr.mean(-1), entropy.mean(-1))))


# weight_stats of equal weights (every uniform-replay step): computed once, not per update,
# where its ~20 small ops are ~10% of a small DQN step.
UNIFORM_WEIGHT_STATS = dict(zip(WEIGHT_STATS, (1.0, 1.0, 0.0, 1.0)))
