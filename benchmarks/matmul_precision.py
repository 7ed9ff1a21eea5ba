"""Issue 19's lead ``torch.set_float32_matmul_precision("medium")``: oneDNN then runs fp32 matmuls
on bf16 (AMX) inside the kernel, with fp32 inputs, outputs and accumulation, so no autocast casts.
Measured two ways, medians of interleaved repeats:

1. every matmul shape of one SAC update (HalfCheetah sizes, batch 256), fp32 against "medium";
2. the SAC learning step (one seed, and 4 seeds fused) in fp32, in fp32 with only the hidden
   256x256 layers' matmuls (forward and backward) at bf16 precision, and in the shipped
   ``precision=bf16`` (autocast). The variant is built here by swapping the hidden layers'
   forward for an autograd Function that sets the precision around its own matmuls (a global
   "medium" slows the thin input and output layers, part 1); it is not in the package.

    python benchmarks/matmul_precision.py [threads, default 2]
"""
from __future__ import annotations

import contextlib
import statistics
import sys
import time
from pathlib import Path

import torch
from torch import nn

sys.path.insert(0, str(Path(__file__).resolve().parent))
import update_speed as U  # noqa: E402
from ensemble_layer import _us  # noqa: E402

from discor_platform.agents import networks as N  # noqa: E402
from discor_platform.config.schema import register  # noqa: E402

_precision = torch._C._set_fp32_precision_setter  # what torch.backends.mkldnn.matmul.fp32_precision sets


@contextlib.contextmanager
def bf16_matmuls():
    _precision("mkldnn", "matmul", "bf16")
    try:
        yield
    finally:
        _precision("mkldnn", "matmul", "none")


def shapes() -> None:
    """The matmuls of one SAC update, by kind and shape (from torch.profiler's record_shapes)."""
    r = torch.randn
    cases = {
        "bmm [2,256,256]x[2,256,256] (critic hidden, backward)": lambda: torch.bmm(A, B),
        "baddbmm [2,256,256]x[2,256,256] (critic hidden)": lambda: torch.baddbmm(b256, A, B.transpose(1, 2)),
        "baddbmm [2,256,23]x[2,23,256] (critic input)": lambda: torch.baddbmm(b256, X23, W23),
        "baddbmm [2,256,256]x[2,256,1] (critic output)": lambda: torch.baddbmm(b1, A, W1),
        "addmm [256,256]x[256,256] (actor hidden)": lambda: torch.addmm(v256, M, M2.t()),
        "addmm [256,17]x[17,256] (actor input)": lambda: torch.addmm(v256, X17, W17),
        "mm [256,12]x[12,256] (actor output, backward)": lambda: torch.mm(G12, W12),
    }
    A, B, b256, b1 = r(2, 256, 256), r(2, 256, 256), r(2, 1, 256), r(2, 1, 1)
    X23, W23, W1 = r(2, 256, 23), r(2, 23, 256), r(2, 256, 1)
    M, M2, v256, X17, W17 = r(256, 256), r(256, 256), r(256), r(256, 17), r(17, 256)
    G12, W12 = r(256, 12), r(12, 256)
    print("matmul shapes, us per call: fp32 | matmul precision bf16")
    for name, f in cases.items():
        fp32 = _us(f, n=100)
        with bf16_matmuls():
            medium = _us(f, n=100)
        print(f"  {name}: {fp32:.0f} | {medium:.0f} ({fp32 / medium:.2f}x)")


class _EnsembleHidden(torch.autograd.Function):
    """baddbmm(bias, x, W^T) with its three products at bf16 matmul precision."""

    @staticmethod
    def forward(ctx, bias, x, weight):
        with bf16_matmuls():
            out = torch.baddbmm(bias, x, weight.transpose(1, 2))
        ctx.save_for_backward(x, weight)
        return out

    @staticmethod
    def backward(ctx, g):
        x, weight = ctx.saved_tensors
        with bf16_matmuls():
            gx = torch.bmm(g, weight) if ctx.needs_input_grad[1] else None
            gw = torch.bmm(g.transpose(1, 2), x) if ctx.needs_input_grad[2] else None
        return (g.sum(1, keepdim=True) if ctx.needs_input_grad[0] else None), gx, gw


class _LinearHidden(torch.autograd.Function):
    @staticmethod
    def forward(ctx, x, weight, bias):
        with bf16_matmuls():
            out = torch.addmm(bias, x, weight.t())
        ctx.save_for_backward(x, weight)
        return out

    @staticmethod
    def backward(ctx, g):
        x, weight = ctx.saved_tensors
        with bf16_matmuls():
            gx = g.mm(weight) if ctx.needs_input_grad[0] else None
            gw = g.t().mm(x) if ctx.needs_input_grad[1] else None
        return gx, gw, (g.sum(0) if ctx.needs_input_grad[2] else None)


_SHIPPED = (N.EnsembleLinear.forward, nn.Linear.forward)


def _hidden(out_dim: int, in_dim: int) -> bool:
    return out_dim >= 64 and in_dim >= 64


def _ensemble_forward(self, x):
    if not _hidden(*self.weight.shape[1:]):
        return _SHIPPED[0](self, x)
    if torch.is_grad_enabled():
        return _EnsembleHidden.apply(self.bias, x, self.weight)
    with bf16_matmuls():
        return torch.baddbmm(self.bias, x, self.weight.transpose(1, 2))


def _linear_forward(self, x):
    if not _hidden(*self.weight.shape) or x.dim() != 2:
        return _SHIPPED[1](self, x)
    if torch.is_grad_enabled():
        return _LinearHidden.apply(x, self.weight, self.bias)
    with bf16_matmuls():
        return torch.addmm(self.bias, x, self.weight.t())


def _hidden_bf16(on: bool) -> None:
    N.EnsembleLinear.forward, nn.Linear.forward = (_ensemble_forward, _linear_forward) if on else _SHIPPED


def steps(seeds: int) -> None:
    variants = {"fp32": "fp32", "fp32, hidden matmuls bf16": "fp32", "bf16 (autocast, shipped)": "bf16"}
    runs = {name: U.build("sac", prec, False, seeds)[0] for name, prec in variants.items()}
    times = {name: [] for name in runs}
    for name, run in runs.items():
        _hidden_bf16(name.startswith("fp32,"))
        for _ in range(30):
            run()
    for _ in range(7):
        for name, run in runs.items():
            _hidden_bf16(name.startswith("fp32,"))
            t = time.perf_counter()
            for _ in range(50):
                run()
            times[name].append((time.perf_counter() - t) / 50 * 1e3)
    _hidden_bf16(False)
    base = statistics.median(times["fp32"])
    print(f"SAC learning step, {seeds} seed(s), ms per update (x fp32's speed):")
    for name, ts in times.items():
        m = statistics.median(ts)
        print(f"  {name}: {m:.2f} ({base / m:.2f}x) rounds {', '.join(f'{t:.2f}' for t in ts)}")


def main() -> None:
    torch.set_num_threads(int(sys.argv[1]) if len(sys.argv) > 1 else 2)
    register()
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads")
    shapes()
    steps(1)
    steps(4)


if __name__ == "__main__":
    main()
