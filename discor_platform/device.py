"""The learner's device: what ``device=cpu|cuda|auto`` resolves to, the checks that belong to
the process that trains (a sweep's submitting login node may have no GPU), and the setting
CUDA's deterministic mode needs before cuBLAS starts."""
from __future__ import annotations

import os

import torch

from discor_platform.config.errors import ConfigError

# torch's deterministic mode on CUDA needs a fixed cuBLAS workspace, set before the first
# cuBLAS call (torch refuses every matmul otherwise); these are the two settings it accepts.
CUBLAS_VAR = "CUBLAS_WORKSPACE_CONFIG"
DETERMINISTIC_CUBLAS = (":4096:8", ":16:8")


def resolve(name: str) -> torch.device:
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(str(name))


def check_cublas_config(deterministic: bool, device: str = "auto", environ=os.environ) -> None:
    """Refuse a user's CUBLAS_WORKSPACE_CONFIG that deterministic mode cannot run with on CUDA
    (device=cpu never reaches cuBLAS)."""
    value = environ.get(CUBLAS_VAR)
    if deterministic and device != "cpu" and value is not None and value not in DETERMINISTIC_CUBLAS:
        raise ConfigError(f"{CUBLAS_VAR}={value!r} does not let deterministic=true run on CUDA; valid: "
                          f"{', '.join(DETERMINISTIC_CUBLAS)} (or unset it: the run sets {DETERMINISTIC_CUBLAS[0]}), "
                          "or deterministic=false")


def set_cublas_config(deterministic: bool, environ=os.environ, device: str = "auto") -> None:
    """Before any CUDA work: the deterministic workspace, unless the user chose one
    (device=cpu: nothing, it never reaches cuBLAS)."""
    check_cublas_config(deterministic, device, environ)
    if deterministic and device != "cpu":
        environ.setdefault(CUBLAS_VAR, DETERMINISTIC_CUBLAS[0])


def check_in_job(device: str, deterministic: bool) -> None:
    """The checks of the process that trains (each job of a sweep), before any compute."""
    check_cublas_config(deterministic, device)
    if device == "cuda" and not torch.cuda.is_available():
        raise ConfigError("device=cuda but no CUDA device is visible to this process; valid choices here: cpu, auto")
