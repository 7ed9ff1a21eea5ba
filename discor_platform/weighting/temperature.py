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


class Temperature:
    """The rule a DisCor configuration's tau follows (fixed_tau, tau_rule, tau_rate), one helper
    for every mode: ``for_weights`` gives the tau that this step's weights use, ``after_weights``
    the tau after them. tau itself stays with its owner (a tensor per critic online, a float in
    the tabular modes)."""

    def __init__(self, cfg):
        fixed, rule = bool(cfg.fixed_tau), str(cfg.tau_rule)
        self.rate = float(cfg.tau_rate)
        self.moves = not fixed and rule == "moving_average"         # Algorithm 3 line 11
        self.from_exponent = not fixed and rule == "mean_exponent"  # the earlier tabular rule

    def for_weights(self, tau: Number, mean_argument: Number) -> Number:
        """``mean_argument``: the base's mean of the exponent's argument gamma P^pi Delta."""
        return mean_exponent(mean_argument) if self.from_exponent else tau

    def after_weights(self, tau: Number, mean_error: Number) -> Number:
        """``mean_error``: the mean of Delta under the base (the batch, or b over every (s, a))."""
        return moving_average(tau, mean_error, self.rate) if self.moves else tau
