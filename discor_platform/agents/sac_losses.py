"""The SAC equations as pure functions, so each is unit-tested against hand values."""
from __future__ import annotations

import math
from typing import Iterable

import torch
import torch.nn.functional as F

LOG_2 = math.log(2.0)


def tanh_gaussian_log_prob(u: torch.Tensor, mean: torch.Tensor, log_std: torch.Tensor) -> torch.Tensor:
    """log pi(tanh(u)) for u ~ N(mean, exp(log_std)^2), summed over action dimensions.

    The change of variables subtracts log(1 - tanh(u)^2), written as
    2 (log 2 - u - softplus(-2u)) so it stays finite when |tanh(u)| rounds to 1.
    """
    gauss = -0.5 * ((u - mean) / log_std.exp()) ** 2 - log_std - 0.5 * math.log(2 * math.pi)
    correction = 2.0 * (LOG_2 - u - F.softplus(-2.0 * u))
    return (gauss - correction).sum(-1)


# Shapes: per-sample tensors are [B], critic outputs [n_critics, B]; several seeds trained
# together (agents/fused.py) put a seed axis in front ([K, B], [K, n_critics, B]), and each
# loss is then one value per seed: the sum over seeds of independent losses, whose gradient
# for each seed's parameters is that seed's own.

def soft_target(reward, terminated, discount, next_q: torch.Tensor, next_log_prob, alpha):
    """y = r + gamma (1 - d) (min_i Qbar_i(s', a') - alpha log pi(a'|s')), next_q: [n_critics, B].
    ``discount`` is gamma, or gamma^k per sample for n-step returns."""
    return reward + discount * (1.0 - terminated) * (next_q.min(-2).values - alpha * next_log_prob)


def weighted_bellman_loss(q: torch.Tensor, target: torch.Tensor, weights: torch.Tensor) -> torch.Tensor:
    """sum_i sum_b w_ib (Q_i(s_b, a_b) - y_b)^2; weights [B] or [n_critics, B]."""
    w = weights if weights.dim() == q.dim() else weights.unsqueeze(-2)
    return (w * (q - target.unsqueeze(-2)) ** 2).sum((-2, -1))


def actor_loss(q_pi: torch.Tensor, log_prob: torch.Tensor, alpha) -> torch.Tensor:
    """E[alpha log pi(a|s) - min_i Q_i(s, a)], a ~ pi(.|s); q_pi: [n_critics, B]."""
    return (alpha * log_prob - q_pi.min(-2).values).mean(-1)


def alpha_loss(log_alpha: torch.Tensor, log_prob: torch.Tensor, target_entropy: float) -> torch.Tensor:
    """-E[log alpha (log pi + target_entropy)]: raises alpha when entropy < target."""
    return -(log_alpha * (log_prob.detach() + target_entropy)).mean(-1)


@torch.no_grad()
def polyak_(target: Iterable[torch.Tensor], source: Iterable[torch.Tensor], rate: float) -> None:
    """theta_bar <- (1 - rate) theta_bar + rate theta, in one fused call (SAC's tau)."""
    torch._foreach_lerp_(list(target), list(source), rate)
