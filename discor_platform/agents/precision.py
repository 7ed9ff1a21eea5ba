"""The arithmetic of the networks' hidden layers: fp32, or bf16 autocast (AMX / tensor
cores: 3-6x the fp32 matmul rate on this project's CPUs). Parameters, optimiser state, the
output layers and every loss stay fp32 (networks.full_precision), so bf16 changes the
rounding of the hidden activations, not the equations."""
from __future__ import annotations

import contextlib

import torch


def compute(device: torch.device, precision: str):
    """The context an agent's forward and backward passes run under."""
    if precision == "bf16":
        return torch.autocast(device.type, dtype=torch.bfloat16)
    return contextlib.nullcontext()
