"""DisCor's temperature tau, one place for every mode (online DisCor-SAC/DQN, exact FQI, the
sampled oracle). The paper states one rule "for all our experiments" (App. H.2, Algorithm 3
line 11): tau <- (1 - eta) tau + eta mean(Delta), from tau_0 = 10, eta the target-update rate.
``mean_exponent`` is this project's earlier tabular rule, kept as a named variant: tau = the
mean of the exponent's argument gamma P^pi Delta (+1e-6), which makes the weights
exp(-x / mean x) whatever Delta's scale. ``fixed_tau`` keeps tau_0 throughout (an ablation)."""
from __future__ import annotations

from typing import Union

import torch

TAU_EPS = 1e-6  # mean_exponent: keeps tau > 0 when every next-state error is zero

Number = Union[float, torch.Tensor]


def moving_average(tau: Number, mean_error: Number, rate: float) -> Number:
    """(1 - rate) tau + rate mean_error; a tensor tau (one per critic, online) is updated in
    place and returned, a float (exact and sampled tabular) returned."""
    if isinstance(tau, torch.Tensor):
        return tau.lerp_(mean_error, rate)
    return float(tau) + rate * (float(mean_error) - float(tau))


def mean_exponent(mean_argument: float) -> float:
    """The earlier tabular rule: tau = mean of gamma P^pi Delta under the base (+ TAU_EPS)."""
    return float(mean_argument) + TAU_EPS


def follows_moving_average(cfg) -> bool:
    """Whether tau moves by the paper's rule after each use (not fixed, not mean_exponent)."""
    return not cfg.fixed_tau and str(cfg.get("tau_rule", "moving_average")) == "moving_average"
