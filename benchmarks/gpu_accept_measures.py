"""The GPU acceptance script's measuring sections (gpu_accept.py's ``Accept`` derives from
``Measures``): the 1M-frame device replay's memory, ms per learning step, kernels per step and
env steps/s end to end."""
from __future__ import annotations

import sys
from pathlib import Path

from gpu_accept_tools import _has, _kernels

HERE = Path(__file__).resolve().parent


class Measures:
    """Reads ``self.device``, ``self.cuda`` and ``self.smoke`` (Accept sets them)."""

    def memory(self) -> dict:
        if not self.cuda:
            return {"skip": "needs CUDA"}
        import numpy as np
        import torch

        from discor_platform.replay.device_frames import DeviceFrameReplay
        from discor_platform.replay.frames import FrameReplay

        torch.cuda.synchronize()
        base = torch.cuda.memory_allocated()
        replay = DeviceFrameReplay(FrameReplay(1_000_000, (4, 84, 84), (), np.int64), torch.device(self.device), 0)
        torch.cuda.synchronize()
        gb = (torch.cuda.memory_allocated() - base) / 1e9
        del replay
        torch.cuda.empty_cache()
        assert 7.4 <= gb <= 7.8, f"{gb:.2f} GB"
        return {"1M-frame device replay": f"{gb:.2f} GB"}

    def speed(self) -> dict:
        import torch

        from discor_platform.config.schema import register

        sys.path.insert(0, str(HERE))
        import update_speed  # noqa: E402 - benchmarks/ beside this file

        register()
        update_speed.DEVICE = torch.device(self.device)
        n = 5 if self.smoke else 200 if self.cuda else 50  # the CPU form: the same figures, fewer repeats
        variants = [("sac", "fp32", False, 1), ("discor_sac", "fp32", False, 1), ("sac", "fp32", False, 4),
                    ("sac", "fp32", False, 8), ("sac", "bf16", False, 1), ("sac", "fp32", True, 1)]
        if self.smoke:
            variants = variants[:3]
        out = {}
        for algo, precision, compiled, seeds in variants:
            step, k = update_speed.build(algo, precision, compiled, seeds, device_replay=True)
            for _ in range(3):
                step()  # warm-up: compile, lazy state
            times = [update_speed.timed(step, n) for _ in range(3)]
            name = f"{algo} {precision}{' compile' if compiled else ''} seeds={seeds}"
            out[f"ms per learning step: {name}"] = round(1e3 * sorted(times)[1], 3)
        out["kernels per SAC learning step"] = _kernels(update_speed, self.cuda)
        if not self.smoke:
            out.update(self._end_to_end())
        return out

    def _end_to_end(self) -> dict:
        sys.path.insert(0, str(HERE))
        import fused_seeds  # noqa: E402

        out = {}
        for env, seeds, need in (("halfcheetah", 1, "mujoco"), ("halfcheetah", 8, "mujoco"), ("mt10", 1, "metaworld")):
            if not _has(need):
                out[f"env steps/s {env} seeds={seeds}"] = f"skip: {need} is not installed"
                continue
            per_seed = fused_seeds.rate("sac" if env != "mt10" else "discor_sac", 2000 if self.cuda else 400, seeds,
                                        "fp32", env, device=self.device)
            out[f"env steps/s {env} seeds={seeds} (all seeds)"] = round(per_seed * seeds, 1)
        return out
