"""Several seeds of one configuration trained together: their networks stacked into
ensembles (one batched matmul per layer for all seeds), their optimisers one fused kernel.

The seeds stay what K separate runs would be. Each seed's networks are built exactly as a
single run builds them (same seed, same initialisation), then copied into the stacked
tensors, and the single-seed modules are re-pointed at their slice of those tensors: a
seed's ``state_dict`` is therefore a single run's, and a checkpoint written by a fused run
resumes as a single run and the other way round. Adam and RMSprop are element-wise and each seed's loss
depends on its own parameters only, so one step on the stack is K independent steps.
"""
from __future__ import annotations

import copy
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import torch
from torch import nn

from discor_platform.agents.flat import COUNTERS, FlatOptimizer, as_flat_state, flatten_
from discor_platform.agents.networks import EnsembleMLP, NatureCNN, PerActionNet


def _linear_dims(net: nn.Module):
    """(members, [in, hidden..., out]) of an MLP or EnsembleMLP."""
    if isinstance(net, EnsembleMLP):
        dims = [net.layers[0].weight.shape[2]] + [layer.weight.shape[1] for layer in net.layers]
        return net.n, dims
    linears = [m for m in net if isinstance(m, nn.Linear)]
    return 1, [linears[0].in_features] + [m.out_features for m in linears]


def stack_members(nets: Sequence[nn.Module]) -> EnsembleMLP:
    """One EnsembleMLP holding every member of ``nets`` (MLPs or EnsembleMLPs of n members),
    seed-major: members [k n, (k + 1) n) are net k's."""
    n, dims = _linear_dims(nets[0])
    stacked = EnsembleMLP(n * len(nets), dims[0], dims[1:-1], dims[-1]).to(next(nets[0].parameters()).device)
    with torch.no_grad():
        for p, singles in zip(stacked.parameters(), zip(*(net.parameters() for net in nets))):
            p.copy_(torch.stack(singles).reshape(p.shape))
    return stacked


class StackedNatureCNN(nn.Module):
    """K Nature-CNN torsos as one: each convolution grouped by seed (group k holds seed k's
    filters), so the K torsos are one convolution per layer. [K, B, C, H, W] -> [K, B, F]."""

    def __init__(self, torsos: Sequence[NatureCNN]):
        super().__init__()
        K = len(torsos)
        layers = []
        for convs in zip(*([m for m in t.net if isinstance(m, nn.Conv2d)] for t in torsos)):
            c = convs[0]
            g = nn.Conv2d(K * c.in_channels, K * c.out_channels, c.kernel_size, c.stride, groups=K).to(c.weight.device)
            with torch.no_grad():
                g.weight.copy_(torch.cat([m.weight for m in convs]))
                g.bias.copy_(torch.cat([m.bias for m in convs]))
            layers += [g, nn.ReLU()]
        self.net = nn.Sequential(*layers)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        K, B = obs.shape[:2]
        x = obs.transpose(0, 1).reshape(B, -1, *obs.shape[3:]).float() / 255.0  # seed-major channels
        return self.net(x).view(B, K, -1).transpose(0, 1)  # each seed's features in NatureCNN's order


class StackedPerActionNet(nn.Module):
    """K PerActionNets (MLP or Nature CNN torso, MLP head): [K, B, *obs_shape] -> [K, B, A]."""

    def __init__(self, nets: Sequence[PerActionNet]):
        super().__init__()
        if isinstance(nets[0].torso, NatureCNN):
            self.torso = StackedNatureCNN([n.torso for n in nets])
        self.head = stack_members([n.head for n in nets])

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        torso = self._modules.get("torso")
        return self.head(torso(obs) if torso is not None else obs.flatten(2))


def bind_seed_views(singles: Sequence[nn.Module], stacked: nn.Module) -> None:
    """Point each single module's parameters at its seed's slice of ``stacked`` (call after
    the stacked module is flattened: that re-allocates it)."""
    K = len(singles)
    for k, single in enumerate(singles):
        for p, s in zip(single.parameters(), stacked.parameters()):
            p.data = s.data.view(K, *p.shape)[k]


def _seed_blocks(flat: torch.Tensor, module: nn.Module, K: int, k: int):
    """Seed k's slices of a per-element tensor over a stacked module's flat buffer, in the
    order of a single seed's flat buffer (parameter by parameter)."""
    blocks, offset = [], 0
    for p in module.parameters():
        blocks.append(flat[offset:offset + p.numel()].view(K, -1)[k])
        offset += p.numel()
    return blocks


def seed_row(flat: torch.Tensor, module: nn.Module, K: int, k: int) -> torch.Tensor:
    return torch.cat(_seed_blocks(flat, module, K, k))


def _set_seed_row(flat: torch.Tensor, module: nn.Module, K: int, k: int, row: torch.Tensor) -> None:
    blocks = _seed_blocks(flat, module, K, k)
    torch._foreach_copy_(blocks, list(row.split([b.numel() for b in blocks])))


def _seed_state(state: dict, take: Callable[[torch.Tensor], torch.Tensor]) -> dict:
    """An optimiser state_dict over one stacked tensor as seed k's: per-element buffers
    through ``take``, shared counters (Adam's step) as they are."""
    per = {i: {name: v if name in COUNTERS else take(v) for name, v in s.items()}
           for i, s in state["state"].items()}
    return {"state": per, "param_groups": state["param_groups"]}


def _load_seed_state(opt: torch.optim.Optimizer, param: torch.Tensor, state: dict,
                     put: Callable[[torch.Tensor, torch.Tensor], None]) -> None:
    saved = state["state"].get(0)
    if not saved:
        return  # saved before the first step: nothing to restore
    current = opt.state[param]
    for name, v in saved.items():
        if name not in COUNTERS:
            if name not in current:
                current[name] = torch.zeros_like(param)
            put(current[name], v.to(param.device))
        else:
            current[name] = v.to(param.device) if torch.is_tensor(v) else v


class FusedFlatOptimizer(FlatOptimizer):
    """A FlatOptimizer over a stacked module of K seeds, read and written per seed in the
    single-seed FlatOptimizer's format."""

    def __init__(self, module: nn.Module, n_seeds: int, **kwargs):
        super().__init__(module, **kwargs)
        self.n_seeds = n_seeds

    def seed_state_dict(self, k: int) -> dict:
        return _seed_state(self.opt.state_dict(), lambda t: seed_row(t, self.module, self.n_seeds, k))

    def load_seed_state_dict(self, k: int, state: dict) -> None:
        _load_seed_state(self.opt, self.flat, as_flat_state(state),
                         lambda cur, row: _set_seed_row(cur, self.module, self.n_seeds, k, row))


def vector_seed_state_dict(opt: torch.optim.Optimizer, k: int) -> dict:
    """Seed k's state of an optimiser over one [K, ...] tensor (SAC's temperatures)."""
    return _seed_state(opt.state_dict(), lambda t: t[k].clone())


def load_vector_seed_state_dict(opt: torch.optim.Optimizer, param: torch.Tensor, k: int, state: dict) -> None:
    def put(cur, v):
        cur[k] = v

    _load_seed_state(opt, param, state, put)


def stack_params(tensors: List[torch.Tensor], requires_grad: bool) -> torch.Tensor:
    """A leaf [K, ...] tensor from K single-seed tensors, which become views of it."""
    stacked = torch.stack([t.detach() for t in tensors]).requires_grad_(requires_grad)
    for k, t in enumerate(tensors):
        t.data = stacked.data[k]
    return stacked


class Fusable:
    """What makes K single-seed objects (an agent, DisCor's error models) one fused object, in
    one place: each class says which of its networks and tensors are stacked and which
    optimiser each has, how a network is stacked (``stack``) and how a fused optimiser is made
    (``fused_optimizer``; both get ``fuse``'s context, e.g. DisCor's fused agent); ``fuse``,
    ``seed_state_dict`` and ``load_seed_state_dict`` follow.
    A seed's state is its single object's state_dict, optimisers read through the stacks."""
    # network attribute -> its optimiser attribute (None: a target network, not trained)
    fused_networks: Dict[str, Optional[str]] = {}
    # [shape] tensor attribute -> its optimiser attribute or None; stacked to [K, shape]
    fused_tensors: Dict[str, Optional[str]] = {}
    fused_counters: Tuple[str, ...] = ()  # counts all seeds share (they update in step)
    n_seeds = 0  # > 0: fused; its tensors then carry a leading seed axis
    singles = ()  # the single-seed objects, whose tensors are views of the stacks

    def stack(self, name: str, modules: List[nn.Module], *context) -> nn.Module:
        raise NotImplementedError

    def fused_optimizer(self, name: str, stacked, n_seeds: int, *context):
        raise NotImplementedError

    def after_fuse(self, *context) -> None:
        """Anything else the fused object needs (e.g. its forward passes re-bound)."""

    def after_seed_load(self) -> None:
        """Reset what a load invalidates on the fused object, as the single's load does on it."""

    @classmethod
    def fuse(cls, singles, *context):
        K = len(singles)
        self = copy.copy(singles[0])
        self.n_seeds, self.singles = K, list(singles)
        for name, opt in self.fused_networks.items():
            stacked = self.stack(name, [getattr(s, name) for s in singles], *context)
            if opt is None:
                stacked = flatten_(stacked.requires_grad_(False))
            else:  # the optimiser flattens the stack (re-allocates it): before the views are bound
                setattr(self, opt, self.fused_optimizer(opt, stacked, K, *context))
            setattr(self, name, stacked)
            bind_seed_views([getattr(s, name) for s in singles], stacked)
        for name, opt in self.fused_tensors.items():
            tensors = [getattr(s, name) for s in singles]
            setattr(self, name, stack_params(tensors, tensors[0].requires_grad))
            if opt is not None:
                setattr(self, opt, self.fused_optimizer(opt, getattr(self, name), K, *context))
        self.after_fuse(*context)
        return self

    def _tensor_optimizers(self):
        return [(name, opt, getattr(self, opt)) for name, opt in self.fused_tensors.items() if opt is not None]

    def seed_state_dict(self, k: int) -> dict:
        """Seed k's state in its single run's format."""
        state = self.singles[k].state_dict()  # networks and tensors: views of the stacks
        for opt in filter(None, self.fused_networks.values()):
            state[opt] = getattr(self, opt).seed_state_dict(k)
        for _, opt, optimizer in self._tensor_optimizers():
            state[opt] = vector_seed_state_dict(optimizer, k) if optimizer is not None else None
        state.update({c: getattr(self, c) for c in self.fused_counters})
        return state

    def load_seed_state_dict(self, k: int, state: dict) -> None:
        self.singles[k].load_state_dict(state)  # writes through the views into the stacks
        for opt in filter(None, self.fused_networks.values()):
            getattr(self, opt).load_seed_state_dict(k, state[opt])
        for name, opt, optimizer in self._tensor_optimizers():
            if optimizer is not None:
                load_vector_seed_state_dict(optimizer, getattr(self, name), k, state[opt])
        for c in self.fused_counters:
            setattr(self, c, int(state[c]))
        self.after_seed_load()
