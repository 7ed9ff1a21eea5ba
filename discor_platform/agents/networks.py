"""MLPs, including an ensemble MLP that evaluates several members (the twin critics) in
one batched matmul per layer instead of one small kernel per member."""
from __future__ import annotations

import math
from typing import Sequence

import torch
from torch import nn


def full_precision(layer: nn.Module, x: torch.Tensor) -> torch.Tensor:
    """An output layer (Q values, policy mean and scale, errors) in fp32 even under a bf16
    autocast: the hidden layers' matmuls are where the time goes, and Q values of several
    hundred would lose whole units to bf16's 8-bit mantissa."""
    if not torch.amp.is_autocast_available(x.device.type):  # e.g. "meta" (the device-mismatch test)
        return layer(x.float())
    with torch.autocast(x.device.type, enabled=False):
        return layer(x.float())


class MLP(nn.Sequential):
    """Linear-ReLU layers, the last one in full precision (same parameters as nn.Sequential)."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        for layer in list(self)[:-1]:
            x = layer(x)
        return full_precision(self[-1], x)


def mlp(in_dim: int, hidden: Sequence[int], out_dim: int) -> MLP:
    layers, last = [], in_dim
    for h in hidden:
        layers += [nn.Linear(last, h), nn.ReLU()]
        last = h
    layers.append(nn.Linear(last, out_dim))
    return MLP(*layers)


class EnsembleLinear(nn.Module):
    """``n`` independent linear layers; input [n, B, in] -> [n, B, out]."""

    def __init__(self, n: int, in_dim: int, out_dim: int):
        super().__init__()
        self.weight = nn.Parameter(torch.empty(n, out_dim, in_dim))
        self.bias = nn.Parameter(torch.empty(n, 1, out_dim))
        bound = 1.0 / math.sqrt(in_dim)
        for i in range(n):  # the same initialisation as nn.Linear, member by member
            nn.init.kaiming_uniform_(self.weight[i], a=math.sqrt(5))
        nn.init.uniform_(self.bias, -bound, bound)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.baddbmm(self.bias, x, self.weight.transpose(1, 2))


class EnsembleMLP(nn.Module):
    def __init__(self, n: int, in_dim: int, hidden: Sequence[int], out_dim: int):
        super().__init__()
        dims = [in_dim, *hidden, out_dim]
        self.n = n
        self.layers = nn.ModuleList(EnsembleLinear(n, a, b) for a, b in zip(dims[:-1], dims[1:]))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """x: [B, in] (shared by every member) or [n, B, in]."""
        if x.dim() == 2:
            x = x.unsqueeze(0).expand(self.n, -1, -1)
        for layer in self.layers[:-1]:
            x = torch.relu(layer(x))
        return full_precision(self.layers[-1], x)


class StateActionEnsemble(nn.Module):
    """n value heads on (s, a) for continuous actions: the twin critics, DisCor's error models.
    With ``n_seeds`` = K (several seeds trained together) it holds K x n members, seed-major,
    and maps inputs [K, B, .] to [K, n, B]."""

    def __init__(self, n: int, obs_dim: int, act_dim: int, hidden: Sequence[int], n_seeds: int = 0):
        super().__init__()
        self.n, self.n_seeds = n, n_seeds
        self.net = EnsembleMLP(n * max(n_seeds, 1), obs_dim + act_dim, hidden, 1)

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        if not self.n_seeds:
            return self.net(torch.cat([obs.flatten(1), action], dim=-1)).squeeze(-1)  # [n, B]
        x = torch.cat([obs, action], dim=-1)  # [K, B, in]: each seed's batch to its n members
        K, B = x.shape[:2]
        x = x.unsqueeze(1).expand(K, self.n, B, x.shape[-1]).reshape(K * self.n, B, -1)
        return self.net(x).view(K, self.n, B)


class NatureCNN(nn.Module):
    """The Nature-DQN torso (Mnih et al. 2015): uint8 frames [B, C, 84, 84] -> 3136 features."""

    def __init__(self, in_channels: int):
        super().__init__()
        self.net = nn.Sequential(
            nn.Conv2d(in_channels, 32, 8, stride=4), nn.ReLU(),
            nn.Conv2d(32, 64, 4, stride=2), nn.ReLU(),
            nn.Conv2d(64, 64, 3, stride=1), nn.ReLU(), nn.Flatten())

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(obs.float() / 255.0)


class PerActionNet(nn.Module):
    """s -> one value per discrete action: an MLP, or the Nature CNN then an MLP head for
    image observations (3-D observation shapes)."""

    def __init__(self, obs_shape, n_actions: int, hidden: Sequence[int]):
        super().__init__()
        if len(obs_shape) == 3:
            self.torso = NatureCNN(obs_shape[0])
            with torch.no_grad():
                features = self.torso(torch.zeros(1, *obs_shape)).shape[1]
        else:
            self.torso = nn.Flatten()
            features = int(torch.tensor(obs_shape).prod())
        self.head = mlp(features, hidden, n_actions)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.head(self.torso(obs))  # [B, A]


class ActionIndexed(nn.Module):
    """Evaluate a per-action network at given actions: (s, a) -> [1, B], like a critic ensemble of one."""

    def __init__(self, net: nn.Module):
        super().__init__()
        self.net = net

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        q = self.net(obs)  # [B, A] ([K, B, A] for K seeds stacked)
        return q.gather(-1, action.long().unsqueeze(-1)).squeeze(-1).unsqueeze(-2)  # [1, B] ([K, 1, B])

    def per_action(self, obs: torch.Tensor) -> torch.Tensor:
        """Every action's value: [1, B, A] ([K, 1, B, A])."""
        return self.net(obs).unsqueeze(-3)
