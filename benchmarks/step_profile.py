"""Where the SAC learning step's time goes, fp32 against bf16 (issue 19's leads): median ms per
update over 7 interleaved rounds of 50 updates, then torch.profiler's calls and self time per
update (20 updates) for the casts (copy_, _to_copy), the matmul kernels (bmm, baddbmm, addmm, mm)
and Adam, and the top self-time operators in bf16; then one Adam step on a critic-sized flat
buffer through torch's Optimizer.step() and through FlatOptimizer's direct kernel call.
HalfCheetah sizes, as benchmarks/update_speed.py builds them. (Issue 19's lever 1, a cached bf16
copy of each flat buffer, was measured against autocast's per-layer casts with this script at
commit 8763c84, its ``bf16-percast`` variant; it did not pay and was taken out.)

    python benchmarks/step_profile.py [threads, default 1]
"""
from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import torch
from torch.profiler import ProfilerActivity, profile

sys.path.insert(0, str(Path(__file__).resolve().parent))
import update_speed as U  # noqa: E402

from discor_platform.config.schema import register  # noqa: E402

KEYS = ("aten::copy_", "aten::_to_copy", "aten::bmm", "aten::baddbmm", "aten::addmm", "aten::mm",
        "Optimizer.step#Adam.step", "aten::_fused_adam_")


def _build(prec: str):
    step, _ = U.build("sac", prec, False, 1)
    return step


def main() -> None:
    torch.set_num_threads(int(sys.argv[1]) if len(sys.argv) > 1 else 1)
    register()
    steps = {prec: _build(prec) for prec in ("fp32", "bf16")}
    for run in steps.values():
        for _ in range(30):
            run()
    times = {prec: [] for prec in steps}
    for _ in range(7):
        for prec, run in steps.items():
            t = time.perf_counter()
            for _ in range(50):
                run()
            times[prec].append((time.perf_counter() - t) / 50 * 1e3)
    out = {}
    for prec, run in steps.items():
        with profile(activities=[ProfilerActivity.CPU]) as p:
            for _ in range(20):
                run()
        out[prec] = {e.key: (e.count / 20, e.self_cpu_time_total / 20 / 1e3) for e in p.key_averages()}
        print(f"{prec}: {statistics.median(times[prec]):.2f} ms/update "
              f"(rounds {', '.join(f'{t:.2f}' for t in times[prec])})")
    for key in KEYS:
        print(f"{key}: " + ", ".join(f"{prec} {c:.0f} calls {t:.3f} ms" for prec, (c, t) in
                                    ((p, out[p].get(key, (0, 0))) for p in out)))
    print("top self time, bf16 (fp32 beside):")
    for key, (c, t) in sorted(out["bf16"].items(), key=lambda kv: -kv[1][1])[:8]:
        print(f"  {key}: {c:.0f} calls, {t:.3f} ms/update (fp32 {out['fp32'].get(key, (0, 0))[1]:.3f})")
    _adam_overhead()


def _adam_overhead() -> None:
    """One Adam step on a critic-sized flat buffer: torch's Optimizer.step() against the direct
    fused-kernel call FlatOptimizer makes (agents/flat.py), medians of 7 x 200 steps."""
    from discor_platform.agents.flat import FlatOptimizer
    from discor_platform.agents.networks import StateActionEnsemble

    opts = {}
    for name in ("wrapped", "direct"):
        opt = FlatOptimizer(StateActionEnsemble(2, 17, 6, [256, 256]), lr=3e-4)
        opt.flat.grad.normal_()
        opt.step()
        opt._direct = name == "direct"
        opts[name] = opt
    times = {name: [] for name in opts}
    for _ in range(7):
        for name, opt in opts.items():
            t = time.perf_counter()
            for _ in range(200):
                opt.step()
            times[name].append((time.perf_counter() - t) / 200 * 1e6)
    print("Adam step, critic flat buffer (144k): " +
          ", ".join(f"{n} {statistics.median(t):.1f} us" for n, t in times.items()))


if __name__ == "__main__":
    main()
