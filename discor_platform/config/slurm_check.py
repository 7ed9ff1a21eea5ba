"""What precheck asks of a SLURM sweep: is the launcher ours, and do its jobs get the GPU the run
names. CUDA itself is checked in each job (a login node may have no GPU)."""
from __future__ import annotations

import sys
from pathlib import Path
from typing import List

from discor_platform.config.errors import ConfigError


def is_slurm(launcher_option: str, config_dir: str) -> bool:
    """hydra/launcher=slurm, or a site's copy of it (conf/hydra/launcher/<name>.yaml on discor_slurm)."""
    launcher = Path(config_dir) / "hydra" / "launcher" / f"{launcher_option}.yaml"
    return launcher_option == "slurm" or (launcher.is_file() and "discor_slurm" in launcher.read_text())


def slurm_launcher_chosen(overrides: List[str], config_dir: str) -> bool:
    chosen = [o.lstrip("+~").partition("=")[2] for o in overrides if o.lstrip("+~").startswith("hydra/launcher=")]
    return bool(chosen) and is_slurm(chosen[-1], config_dir)


def requested_gpus(launcher) -> int:
    """GPUs per job that a submitit SLURM launcher's settings ask for (gpus_per_node, gpus_per_task, a gres)."""
    extra = launcher.get("additional_parameters") or {}
    gres = str(extra.get("gres", ""))
    from_gres = int(gres.rsplit(":", 1)[-1]) if "gpu" in gres and gres.rsplit(":", 1)[-1].isdigit() else \
        (1 if "gpu" in gres else 0)
    return max(int(launcher.get("gpus_per_node") or 0), int(launcher.get("gpus_per_task") or 0), from_gres)


def check_slurm_devices(devices, launcher) -> None:
    """CUDA is checked in each job (a login node may have no GPU); here, whether the jobs get one."""
    if requested_gpus(launcher) > 0:
        return
    if "cuda" in devices:
        raise ConfigError("device=cuda but the SLURM jobs ask for no GPU (hydra.launcher.gpus_per_node=0); "
                          "set hydra.launcher.gpus_per_node=1, or device=cpu")
    if "auto" in devices:
        print("discor_platform: device=auto with hydra.launcher.gpus_per_node=0: the jobs get no GPU and train on "
              "the CPU (hydra.launcher.gpus_per_node=1 for a GPU)", file=sys.stderr)
