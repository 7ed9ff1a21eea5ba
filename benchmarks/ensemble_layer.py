"""One hidden layer of the twin-critic ensemble ([2, 256, 256] activations, HalfCheetah's
critics), forward only, fp32 and bf16: bias and ReLU as today (relu(baddbmm)) against the bias
added after the matmul in place, and against a bias already broadcast to the output's shape
(issue 19's lever 2: bf16 baddbmm first copies its broadcast bias into the output). Medians of
7 x 300 calls, microseconds.

    python benchmarks/ensemble_layer.py [threads, default 1]
"""
import statistics
import sys
import time

import torch


def _us(f, n: int = 300) -> float:
    for _ in range(30):
        f()
    rounds = []
    for _ in range(7):
        t = time.perf_counter()
        for _ in range(n):
            f()
        rounds.append((time.perf_counter() - t) / n * 1e6)
    return statistics.median(rounds)


def main() -> None:
    torch.set_num_threads(int(sys.argv[1]) if len(sys.argv) > 1 else 1)
    for dtype in (torch.float32, torch.bfloat16):
        x, w = torch.randn(2, 256, 256).to(dtype), torch.randn(2, 256, 256).to(dtype)
        b = torch.randn(2, 1, 256).to(dtype)
        b_full = b.expand(2, 256, 256).contiguous()
        wt = w.transpose(1, 2)
        times = {"relu(baddbmm(b, x, W^T)) (shipped)": _us(lambda: torch.relu(torch.baddbmm(b, x, wt))),
                 "bmm(x, W^T).add_(b).relu_()": _us(lambda: torch.bmm(x, wt).add_(b).relu_()),
                 "relu(baddbmm(b broadcast, x, W^T))": _us(lambda: torch.relu(torch.baddbmm(b_full, x, wt))),
                 "bmm(x, W^T) alone": _us(lambda: torch.bmm(x, wt))}
        print(f"{torch.get_num_threads()} thread(s), {str(dtype)[6:]}: " +
              ", ".join(f"{k} {v:.0f} us" for k, v in times.items()))


if __name__ == "__main__":
    main()
