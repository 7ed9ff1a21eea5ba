"""run.json: what a run is, where and with what it ran. Never dumps the environment
(it may hold credentials such as WANDB_API_KEY); only named, harmless facts."""
from __future__ import annotations

import importlib.metadata
import json
import os
import platform
import re
import socket
import subprocess
import sys
import time
from pathlib import Path

from discor_platform.storage import remove_quietly, write_failure

PACKAGES = ("discor_platform", "torch", "numpy", "gymnasium", "metaworld", "mujoco", "ale-py",
            "hydra-core", "omegaconf", "wandb", "submitit", "hydra-submitit-launcher")


def package_versions() -> dict:
    out = {}
    for name in PACKAGES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = None
    return out


def git_commit() -> dict:
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(["git", "-C", str(here), "rev-parse", "--verify", "-q", "HEAD"],
                             capture_output=True, text=True, timeout=5)
        commit = out.stdout.strip() if out.returncode == 0 else None
        dirty = bool(subprocess.run(["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
                                    capture_output=True, text=True, timeout=5).stdout.strip()) if commit else None
    except (OSError, subprocess.SubprocessError):
        commit, dirty = None, None
    return {"commit": commit, "dirty": dirty}


# The instruction-set flags that decide which kernels torch and oneDNN take (the float bits
# of a run differ between CPUs that differ in them).
ISA_FLAGS = ("avx2", "fma", "avx512f", "avx512_vnni", "avx512_bf16", "amx_tile", "amx_bf16", "amx_int8")


def _cpuinfo() -> dict:
    fields = {}
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                key, _, value = line.partition(":")
                key = key.strip()
                if key in ("model name", "vendor_id", "flags", "Features", "CPU implementer") and key not in fields:
                    fields[key] = value.strip()
    except OSError:
        pass
    return fields


def cpu_info() -> dict:
    """Which CPU made the run and what torch dispatches to on it: the model, its ISA flags,
    torch's CPU capability (the vectorised kernels it picked) and the BLAS / oneDNN it was built
    with. Float results are bit-identical only between runs whose entries here agree."""
    import torch

    info = _cpuinfo()
    flags = set((info.get("flags") or info.get("Features") or "").split())
    config = torch.__config__.show()

    def version_of(pattern: str):
        found = re.search(pattern, config)
        return found.group(1) if found else None

    return {"model": info.get("model name") or platform.processor() or None,
            "vendor": info.get("vendor_id"),
            "logical_cpus": os.cpu_count(),
            "isa_flags": [f for f in ISA_FLAGS if f in flags],
            "torch_cpu_capability": torch.backends.cpu.get_cpu_capability(),
            "blas": version_of(r"BLAS_INFO=([^,\s]+)"),
            "mkl": version_of(r"Math Kernel Library Version ([\d.]+)"),
            "onednn": version_of(r"MKL-DNN (v[\d.]+)") if torch.backends.mkldnn.is_available() else None}


def device_info(device) -> dict:
    """The learner's device: its kind and, on CUDA, the GPU's name."""
    import torch

    gpu = torch.cuda.get_device_name(device) if device.type == "cuda" else None
    return {"device": device.type, "gpu": gpu}


def now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%S%z")


class RunInfo:
    def __init__(self, path: Path):
        self.path = Path(path)
        self.data = json.loads(self.path.read_text()) if self.path.exists() else {}

    def update(self, **fields) -> None:
        self.data.update(fields)
        tmp = self.path.with_suffix(".json.tmp")
        try:
            tmp.write_text(json.dumps(self.data, indent=2, default=str) + "\n")
            os.replace(tmp, self.path)
        except OSError as err:  # the old run.json stays whole
            remove_quietly(tmp)
            raise write_failure(self.path, err) from err

    def record_device(self, device) -> None:
        """The device of the first start; a later start on another (a GPU checkpoint resumed
        with device=cpu, rng_state.py) is listed in device_resumed_on."""
        used = device_info(device)
        if "device" not in self.data:
            self.update(**used)
        elif {"device": self.data["device"], "gpu": self.data.get("gpu")} != used and \
                used not in self.data.get("device_resumed_on", []):
            self.update(device_resumed_on=self.data.get("device_resumed_on", []) + [used])

    def start(self, cfg, choices: dict) -> None:
        first = not self.data
        fields = dict(
            status="running",
            experiment=cfg.experiment,
            env=choices.get("env"),
            algo=choices.get("algo"),
            weighting=choices.get("algo/weighting"),
            seed=int(cfg.seed),
            git=git_commit(),
            versions=package_versions(),
            python=sys.version.split()[0],
            host=socket.gethostname(),
            platform=platform.platform(),
            slurm_job_id=os.environ.get("SLURM_JOB_ID"),
            slurm_array_job_id=os.environ.get("SLURM_ARRAY_JOB_ID"),
            slurm_array_task_id=os.environ.get("SLURM_ARRAY_TASK_ID"),
            # SLURM counts the requeues of a job in SLURM_RESTART_COUNT.
            slurm_restart_count=int(os.environ.get("SLURM_RESTART_COUNT", 0)) if "SLURM_JOB_ID" in os.environ else None,
            last_start=now(),
        )
        weighting = cfg.algo.get("weighting") or {}
        if "next_actions" in weighting and cfg.algo.get("name") == "sac":  # which DisCor-SAC reading ran
            fields["discor_next_actions"] = str(weighting["next_actions"])
        cpu = cpu_info()
        kind = {k: v for k, v in cpu.items() if k != "logical_cpus"}  # the bits do not depend on the count
        if first:
            fields["cpu"] = cpu
        else:  # a run started before the field existed keeps not naming its first CPU
            seen = [self.data.get("cpu")] + list(self.data.get("cpu_resumed_on", []))
            if all(s is None or {k: v for k, v in s.items() if k != "logical_cpus"} != kind for s in seen):
                fields["cpu_resumed_on"] = self.data.get("cpu_resumed_on", []) + [cpu]  # later steps: its bits
        if first:
            fields["start_time"] = fields["last_start"]
            fields["starts"] = 1
        else:
            fields["starts"] = int(self.data.get("starts", 1)) + 1
        self.update(**fields)
