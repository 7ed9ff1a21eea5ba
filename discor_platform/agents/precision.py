"""The arithmetic of the networks' hidden layers: fp32, or bf16 autocast (AMX / tensor
cores: 3-6x the fp32 matmul rate on this project's CPUs). Parameters, optimiser state, the
output layers and every loss stay fp32 (networks.full_precision), so bf16 changes the
rounding of the hidden activations, not the equations.

Under bf16 a flattened network's hidden layers take their weights from one bf16 copy of its
flat buffer, cast again only when the fp32 buffer has changed (an optimiser step, a Polyak
update, a load): autocast itself casts every weight in every region, and its backward casts
every gradient, one small kernel each (the profile is in benchmarks/README.md)."""
from __future__ import annotations

import contextlib
from typing import List, Optional

import torch
from torch import nn

from discor_platform.agents.flat import flat_buffer

_COPY = "_bf16_copy"


def compute(device: torch.device, precision: str):
    """The context an agent's forward and backward passes run under."""
    if precision == "bf16":
        return torch.autocast(device.type, dtype=torch.bfloat16)
    return contextlib.nullcontext()


class _Cast(torch.autograd.Function):
    """A bf16 span that stands for fp32 parameters: forward hands out the cached copy, backward
    casts the span's gradient once and gives each parameter its slice."""

    @staticmethod
    def forward(ctx, span, *params):
        ctx.shapes = [p.shape for p in params]
        return span.view_as(span)

    @staticmethod
    def backward(ctx, grad):
        grad = grad.float()
        sizes = [s.numel() for s in ctx.shapes]
        return (None, *(g.view(s) for g, s in zip(grad.split(sizes), ctx.shapes)))


def _bf16_copy(owner: nn.Module, flat: torch.Tensor) -> torch.Tensor:
    """The owner's flat buffer in bf16, kept in its __dict__ (not a parameter or buffer) and
    cast again when the buffer is another one or was written in place (its version, or a
    parameter's: a write through a parameter bumps that view's counter alone)."""
    key = (id(flat), flat.data_ptr(), flat._version, *(p._version for p in owner.__dict__["_flat_params"]))
    hit = owner.__dict__.get(_COPY)
    if hit is None or hit[0] != key:
        with torch.no_grad():
            hit = (key, flat.to(torch.bfloat16))
        owner.__dict__[_COPY] = hit
    return hit[1]


def half_weights(module: nn.Module) -> Optional[List[torch.Tensor]]:
    """``module``'s parameters in bf16, in order, from its flattened network's cached copy, when
    a bf16 autocast is on; None otherwise (fp32, or a network without a flat buffer)."""
    span_of = module.__dict__.get("_flat_span")
    if span_of is None:
        return None
    owner, params, sizes = span_of
    device = params[0].device.type
    if not torch.is_autocast_enabled(device) or torch.get_autocast_dtype(device) != torch.bfloat16:
        return None
    flat = flat_buffer(owner)
    if flat is None:
        return None
    start = (params[0].data_ptr() - flat.data_ptr()) // flat.element_size()
    span = _bf16_copy(owner, flat)[start:start + sum(sizes)]
    if torch.is_grad_enabled() and params[0].requires_grad:
        span = _Cast.apply(span, *params)
    return [w.view(p.shape) for w, p in zip(span.split(sizes), params)]
