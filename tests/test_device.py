"""The CUDA path's first-use failures, caught on CPU: cuBLAS's deterministic workspace is set
before any CUDA work (and a wrong one refused), CUDA is checked in the process that trains
(a SLURM login node may have none), and a SLURM sweep that asks for CUDA asks for a GPU."""
import importlib.util

import pytest

from conftest import cli
from discor_platform.config.errors import ConfigError
from discor_platform.device import check_cublas_config, set_cublas_config


def test_deterministic_runs_get_the_deterministic_cublas_workspace_and_keep_a_users():
    env = {}
    set_cublas_config(True, env)
    assert env == {"CUBLAS_WORKSPACE_CONFIG": ":4096:8"}
    env = {"CUBLAS_WORKSPACE_CONFIG": ":16:8"}
    set_cublas_config(True, env)
    assert env == {"CUBLAS_WORKSPACE_CONFIG": ":16:8"}
    env = {}
    set_cublas_config(False, env)  # non-deterministic runs need nothing
    assert env == {}


def test_a_workspace_deterministic_mode_cannot_use_is_refused_unless_it_never_reaches_cuda():
    with pytest.raises(ConfigError, match=r"CUBLAS_WORKSPACE_CONFIG=':0:0'.*valid: :4096:8, :16:8"):
        check_cublas_config(True, "cuda", {"CUBLAS_WORKSPACE_CONFIG": ":0:0"})
    with pytest.raises(ConfigError):
        set_cublas_config(True, {"CUBLAS_WORKSPACE_CONFIG": ":0:0"})
    check_cublas_config(True, "cpu", {"CUBLAS_WORKSPACE_CONFIG": ":0:0"})  # device=cpu: no cuBLAS
    check_cublas_config(False, "cuda", {"CUBLAS_WORKSPACE_CONFIG": ":0:0"})


def test_a_run_sets_the_workspace_before_it_trains(workdir):
    import os

    import torch

    from discor_platform.lane import set_determinism

    saved = os.environ.pop("CUBLAS_WORKSPACE_CONFIG", None)
    try:
        set_determinism(True)
        assert os.environ["CUBLAS_WORKSPACE_CONFIG"] == ":4096:8"
    finally:
        os.environ.pop("CUBLAS_WORKSPACE_CONFIG", None)
        if saved is not None:
            os.environ["CUBLAS_WORKSPACE_CONFIG"] = saved
        torch.use_deterministic_algorithms(False)


def test_a_wrong_workspace_is_refused_by_the_cli_before_anything_is_written(workdir):
    out = cli(["env=pendulum", "device=auto"], workdir, check=False, env={"CUBLAS_WORKSPACE_CONFIG": ":1:1"})
    assert out.returncode != 0
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert lines == ["discor_platform: error: CUBLAS_WORKSPACE_CONFIG=':1:1' does not let deterministic=true run on "
                     "CUDA; valid: :4096:8, :16:8 (or unset it: the run sets :4096:8), or deterministic=false"]
    assert list(workdir.iterdir()) == []  # no run directory, no .hydra, no lock


def _precheck(overrides):
    """The pre-check as main() runs it: after the schema and the SLURM launcher are registered."""
    from discor_platform.__main__ import _register_slurm_launcher, config_dir
    from discor_platform.config.precheck import precheck
    from discor_platform.config.schema import register

    register()
    _register_slurm_launcher()
    precheck(overrides, config_dir(), multirun=True)


needs_slurm_extra = pytest.mark.skipif(importlib.util.find_spec("hydra_plugins.hydra_submitit_launcher") is None,
                                       reason="the slurm extra is not installed")


@needs_slurm_extra
def test_a_slurm_sweep_on_cuda_is_not_refused_for_the_login_nodes_lack_of_a_gpu(capsys):
    import torch

    assert not torch.cuda.is_available()  # this machine is the GPU-less login node
    _precheck(["hydra/launcher=slurm", "hydra.launcher.gpus_per_node=1", "env=pendulum", "device=cuda", "seed=0,1"])
    _precheck(["hydra/launcher=slurm", "+hydra.launcher.additional_parameters.gres=gpu:a100:2", "env=pendulum",
               "device=cuda"])


@needs_slurm_extra
def test_a_slurm_sweep_on_cuda_that_asks_for_no_gpu_is_refused_and_auto_says_it_trains_on_cpu(capsys):
    with pytest.raises(ConfigError, match=r"device=cuda but the SLURM jobs ask for no GPU .*gpus_per_node=1"):
        _precheck(["hydra/launcher=slurm", "env=pendulum", "device=cpu,cuda"])
    _precheck(["hydra/launcher=slurm", "env=pendulum", "device=auto"])
    assert "device=auto with hydra.launcher.gpus_per_node=0: the jobs get no GPU and train on the CPU" in \
        capsys.readouterr().err


def test_a_local_run_on_cuda_without_one_is_refused_before_anything_is_written(workdir):
    out = cli(["env=pendulum", "device=cuda"], workdir, check=False)
    assert out.returncode != 0 and "device=cuda but no CUDA device is visible" in out.stderr
    assert list(workdir.iterdir()) == []  # no run directory, no .hydra, no lock


def test_the_job_checks_cuda_itself():
    from discor_platform.device import check_in_job

    with pytest.raises(ConfigError, match="device=cuda but no CUDA device is visible to this process"):
        check_in_job("cuda", True)
    check_in_job("auto", True)


def test_a_cpu_run_ignores_a_workspace_only_cuda_reads(workdir):
    """device=cpu never reaches cuBLAS: a workspace CUDA's deterministic mode refuses does not
    stop it (it was refused after the run directory was written)."""
    out = cli(["env=pendulum", "experiment=smoke", "device=cpu", "trainer.total_steps=120"], workdir,
              env={"CUBLAS_WORKSPACE_CONFIG": ":1:1"})
    assert "finished" in out.stdout


def test_a_run_resumed_on_another_device_is_the_same_run_and_run_json_lists_its_devices(workdir, monkeypatch):
    import json

    import torch

    from discor_platform.logging.metadata import RunInfo

    args = ["env=pendulum", "experiment=smoke", "trainer.total_steps=120", "hydra.run.dir=run"]
    cli([*args, "device=cpu"], workdir)
    again = cli([*args, "device=auto"], workdir)  # the same directory, given another device
    assert "already finished" in again.stdout  # accepted as the same run, not refused as another configuration
    info = json.loads((workdir / "run" / "run.json").read_text())
    assert (info["device"], info["gpu"]) == ("cpu", None) and "device_resumed_on" not in info
    monkeypatch.setattr(torch.cuda, "get_device_name", lambda device=None: "NVIDIA H100 80GB HBM3")
    record = RunInfo(workdir / "run" / "run.json")
    for device in ("cuda", "cuda", "cpu"):  # resumed on a GPU node, again there, then back on the CPU
        record.record_device(torch.device(device))
    assert record.data["device_resumed_on"] == [{"device": "cuda", "gpu": "NVIDIA H100 80GB HBM3"}]
