"""The GPU acceptance script's small helpers (gpu_accept.py): the wheels installed offline,
checkpoint comparisons, the kernel count of one learning step, and the summary table."""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def install_wheels(wheels: Path) -> dict:
    """The carried wheels, installed offline into a folder beside them; returns the environment
    the CLI's subprocesses need (that folder and this checkout on PYTHONPATH)."""
    site = Path(tempfile.gettempdir()) / "gpu_accept_site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-index", "--no-deps", "--no-compile",
                    "--upgrade", "--target", str(site), *map(str, sorted(wheels.glob("*.whl")))], check=True)
    sys.path[:0] = [str(site), str(REPO)]
    return {"PYTHONPATH": os.pathsep.join([str(site), str(REPO), os.environ.get("PYTHONPATH", "")])}


def _has(module: str) -> bool:
    import importlib.util

    return importlib.util.find_spec(module) is not None


def _wait_for(ready, timeout=300.0) -> None:
    t0 = time.time()
    while not ready():
        if time.time() - t0 > timeout:
            raise TimeoutError("no checkpoint appeared")
        time.sleep(0.05)


def _differences(a, b, torch, path="agent") -> list:
    if isinstance(a, torch.Tensor):
        return [] if torch.equal(a.cpu(), b.cpu()) else [path]
    if isinstance(a, dict):
        if a.keys() != b.keys():
            return [path]
        return [d for k in a for d in _differences(a[k], b[k], torch, f"{path}.{k}")]
    if isinstance(a, (list, tuple)):
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in _differences(x, y, torch, f"{path}[{i}]")]
    return [] if a == b else [path]


def _count(a, torch) -> int:
    if isinstance(a, torch.Tensor):
        return 1
    if isinstance(a, dict):
        return sum(_count(v, torch) for v in a.values())
    if isinstance(a, (list, tuple)):
        return sum(_count(v, torch) for v in a)
    return 0


def _kernels(update_speed, cuda: bool):
    """Device kernels launched by one SAC learning step (CPU: the operators run)."""
    from torch.profiler import ProfilerActivity, profile

    step, _ = update_speed.build("sac", "fp32", False, 1, device_replay=True)
    step()
    activity = ProfilerActivity.CUDA if cuda else ProfilerActivity.CPU
    with profile(activities=[activity]) as prof:
        step()
    events = prof.key_averages()
    if cuda:
        return sum(e.count for e in events if e.device_type.name == "CUDA")
    return sum(e.count for e in events if e.key.startswith("aten::"))


def _summary(report: dict) -> str:
    lines = [f"# GPU acceptance on {report['device']}{' (smoke)' if report['smoke'] else ''}: {report['seconds']} s",
             "", "| section | status | seconds | detail |", "| --- | --- | --- | --- |"]
    for name, s in report["sections"].items():
        detail = s["detail"] if s["status"] != "FAIL" else s["detail"].strip().splitlines()[-1]
        if isinstance(detail, dict):
            detail = "; ".join(f"{k}: {v}" for k, v in detail.items() if k != "packages")
        lines.append(f"| {name} | {s['status']} | {s['seconds']} | {str(detail).replace('|', '/')} |")
    return "\n".join(lines) + "\n"
