"""One contiguous buffer per network. Every parameter, and its gradient, becomes a view into
a flat tensor, so the optimiser step, zeroing the gradients and the Polyak update are one
kernel each instead of one per tensor: on a CPU, where a small SAC update is bound by
per-operation overhead, that is ~30% of the update (the profile is in benchmarks/README.md).
The module's parameters, state_dict and initialisation are unchanged."""
from __future__ import annotations

import torch
from torch import nn

COUNTERS = ("step",)  # optimiser state shared by all elements; every other entry is per element
_KEY = "_flat_buffers"  # kept in the module's __dict__: not a parameter, not in state_dict


def flatten_(module: nn.Module) -> nn.Module:
    """Make ``module``'s parameters (and gradients, if they require grad) views into one
    buffer. Call after ``.to(device)`` and after any ``copy.deepcopy``: both re-allocate."""
    params = list(module.parameters())
    flat = torch.cat([p.detach().reshape(-1) for p in params])
    grad = torch.zeros_like(flat) if any(p.requires_grad for p in params) else None
    offset = 0
    for p in params:
        n = p.numel()
        p.data = flat[offset:offset + n].view_as(p)
        if grad is not None:
            # Backward accumulates into an existing .grad in place, so the views stay views.
            p.grad = grad[offset:offset + n].view_as(p)
        offset += n
    flat.grad = grad
    module.__dict__[_KEY] = flat
    return module


def flat_buffer(module: nn.Module) -> torch.Tensor | None:
    flat = module.__dict__.get(_KEY)
    if flat is None:
        return None
    first = next(module.parameters())
    # A later .to() or load that re-allocated a parameter breaks the view: fall back.
    return flat if first.data_ptr() == flat.data_ptr() else None


def matched_tensors(target: nn.Module, online: nn.Module):
    """The two modules' parameters as matching tensor lists for a target update (Polyak,
    hard copy): their flat buffers when both have one (one kernel), else tensor by tensor."""
    t, o = flat_buffer(target), flat_buffer(online)
    if t is not None and o is not None:
        return [t], [o]
    return list(target.parameters()), list(online.parameters())


@torch.no_grad()
def hard_update_(target: nn.Module, online: nn.Module) -> None:
    """theta_bar <- theta (DQN's periodic target copy)."""
    torch._foreach_copy_(*matched_tensors(target, online))


class FlatOptimizer:
    """A torch optimiser over one flattened module: the same update, element by element, as
    over the module's parameters. Adam uses torch's fused kernel (CPU and CUDA)."""

    def __init__(self, module: nn.Module, optimizer=torch.optim.Adam, **kwargs):
        self.module = flatten_(module)
        self.flat = flat_buffer(module)
        if optimizer is torch.optim.Adam and self.flat.device.type in ("cpu", "cuda"):
            kwargs["fused"] = True
        self.opt = optimizer([self.flat], **kwargs)
        g = self.opt.param_groups[0]
        self._direct = kwargs.get("fused", False) and not (
            g["amsgrad"] or g["differentiable"] or g["capturable"] or g.get("decoupled_weight_decay", False)
            or isinstance(g["lr"], torch.Tensor))

    def zero_grad(self) -> None:
        self.flat.grad.zero_()

    def step(self) -> None:
        if self._direct and self.opt.state:
            self._fused_adam_step()
        else:
            self.opt.step()  # (the first step also creates the moments, as torch does)

    @torch.no_grad()
    def _fused_adam_step(self) -> None:
        """torch.optim.Adam(fused=True).step() on the one flat tensor without its Python wrapper
        (grouping by device and dtype, hooks, checks: ~50 us a step here, the kernel's own time
        on a small network): the same two calls with the same arguments."""
        g, s = self.opt.param_groups[0], self.opt.state[self.flat]
        torch._foreach_add_([s["step"]], 1)
        torch._fused_adam_([self.flat], [self.flat.grad], [s["exp_avg"]], [s["exp_avg_sq"]], [], [s["step"]],
                           amsgrad=False, lr=g["lr"], beta1=g["betas"][0], beta2=g["betas"][1],
                           weight_decay=g["weight_decay"], eps=g["eps"], maximize=g["maximize"],
                           grad_scale=None, found_inf=None)

    def state_dict(self) -> dict:
        return self.opt.state_dict()

    def load_state_dict(self, state: dict) -> None:
        self.opt.load_state_dict(as_flat_state(state))


def as_flat_state(state: dict) -> dict:
    """A checkpoint's optimiser state over the separate parameters (before flattening) as the
    state over the one flat buffer: the moments concatenated in parameter order."""
    ids = state["param_groups"][0]["params"]
    if len(ids) == 1:
        return state
    per = [state["state"].get(i) for i in ids]
    if any(s is None for s in per):  # saved before the first step: no moments yet
        merged = {}
    else:
        # per-element buffers (Adam's moments, RMSprop's averages) concatenated; counters shared
        merged = {k: v if k in COUNTERS else torch.cat([s[k].reshape(-1) for s in per]) for k, v in per[0].items()}
    group = dict(state["param_groups"][0], params=[0])
    return {"state": {0: merged} if merged else {}, "param_groups": [group]}
