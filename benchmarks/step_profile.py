"""Where the SAC learning step's time goes, fp32 against bf16 (issue 19's leads): median ms per
update over 5 x 50 updates, then torch.profiler's calls and self time per update (20 updates) for
the casts (copy_, _to_copy), the matmul kernels (bmm, baddbmm, addmm, mm) and Adam, and the top
self-time operators in bf16. HalfCheetah sizes, as benchmarks/update_speed.py builds them.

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


def main() -> None:
    torch.set_num_threads(int(sys.argv[1]) if len(sys.argv) > 1 else 1)
    register()
    out = {}
    for prec in ("fp32", "bf16"):
        step, _ = U.build("sac", prec, False, 1)
        for _ in range(30):
            step()
        times = []
        for _ in range(5):
            t = time.perf_counter()
            for _ in range(50):
                step()
            times.append((time.perf_counter() - t) / 50 * 1e3)
        with profile(activities=[ProfilerActivity.CPU]) as p:
            for _ in range(20):
                step()
        out[prec] = {e.key: (e.count / 20, e.self_cpu_time_total / 20 / 1e3) for e in p.key_averages()}
        print(f"{prec}: {statistics.median(times):.2f} ms/update (repeats {', '.join(f'{t:.2f}' for t in times)})")
    for key in KEYS:
        print(f"{key}: " + ", ".join(f"{prec} {c:.0f} calls {t:.3f} ms" for prec, (c, t) in
                                    ((p, out[p].get(key, (0, 0))) for p in out)))
    print("top self time, bf16 (fp32 beside):")
    for key, (c, t) in sorted(out["bf16"].items(), key=lambda kv: -kv[1][1])[:8]:
        print(f"  {key}: {c:.0f} calls, {t:.3f} ms/update (fp32 {out['fp32'].get(key, (0, 0))[1]:.3f})")


if __name__ == "__main__":
    main()
