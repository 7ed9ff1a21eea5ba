"""The twin critics' forward and backward (HalfCheetah sizes: [2, 256, 23] -> 256 -> 256 -> 1, a
weighted squared loss) through autograd's own nodes against one hand-written autograd Function
(the same products, ReLU in place, its mask applied in place in backward). Checks the two give
the same bits, then times them, medians of 7 interleaved rounds of 200.

    python benchmarks/critic_backward.py [threads, default 2]
"""
from __future__ import annotations

import statistics
import sys
import time

import torch

N, B, DIMS = 2, 256, (23, 256, 256, 1)


class _Critics(torch.autograd.Function):
    @staticmethod
    def forward(ctx, x, *params):
        layers = len(params) // 2
        weights, biases = params[:layers], params[layers:]
        acts = [x]
        for w, b in zip(weights[:-1], biases[:-1]):
            acts.append(torch.baddbmm(b, acts[-1], w.transpose(1, 2)).relu_())
        ctx.save_for_backward(*acts, *weights)
        return torch.baddbmm(biases[-1], acts[-1], weights[-1].transpose(1, 2))

    @staticmethod
    def backward(ctx, g):
        saved = ctx.saved_tensors
        layers = len(saved) // 2
        acts, weights = saved[:layers], saved[layers:]
        gw, gb = [None] * layers, [None] * layers
        for i in reversed(range(layers)):
            gw[i] = torch.bmm(g.transpose(1, 2), acts[i])
            gb[i] = g.sum(1, keepdim=True)
            if i:
                g = torch.bmm(g, weights[i]).masked_fill_(acts[i] <= 0, 0)
        return (None, *gw, *gb)


def main() -> None:
    torch.set_num_threads(int(sys.argv[1]) if len(sys.argv) > 1 else 2)
    torch.manual_seed(0)
    weights = [(torch.randn(N, o, i) * 0.05).requires_grad_() for i, o in zip(DIMS[:-1], DIMS[1:])]
    biases = [(torch.randn(N, 1, o) * 0.05).requires_grad_() for o in DIMS[1:]]
    params = weights + biases
    x, y = torch.randn(B, DIMS[0]).expand(N, -1, -1), torch.randn(N, B)

    def autograd_nodes():
        h = x
        for w, b in zip(weights[:-1], biases[:-1]):
            h = torch.relu(torch.baddbmm(b, h, w.transpose(1, 2)))
        return torch.baddbmm(biases[-1], h, weights[-1].transpose(1, 2))

    def one_function():
        return _Critics.apply(x, *params)

    def step(forward):
        loss = ((forward().squeeze(-1) - y) ** 2).mean()
        for p in params:
            p.grad = None
        loss.backward()
        return [p.grad.clone() for p in params]

    same = all(torch.equal(a, b) for a, b in zip(step(autograd_nodes), step(one_function)))
    variants = {"autograd's nodes": autograd_nodes, "one hand-written Function": one_function}
    times = {name: [] for name in variants}
    for f in variants.values():
        for _ in range(50):
            step(f)
    for _ in range(7):
        for name, f in variants.items():
            t = time.perf_counter()
            for _ in range(200):
                step(f)
            times[name].append((time.perf_counter() - t) / 200 * 1e6)
    print(f"{torch.get_num_threads()} threads; gradients bit-identical: {same}")
    for name, ts in times.items():
        print(f"  {name}: {statistics.median(ts):.0f} us per forward + backward")


if __name__ == "__main__":
    main()
