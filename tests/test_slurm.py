"""Sweeps on a real one-node SLURM cluster through hydra's submitit launcher: a job array,
pre-emption with exact resume, and a real failure reported as failed. `.ci/run` starts the
cluster with ../shared/tools/local-slurm/start.sh; elsewhere these tests skip."""
import glob
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import TINY, cli, run_dirs

CONF = (os.environ.get("SLURM_CONF")
        or os.path.join(os.environ.get("TMPDIR", "/tmp"), "local-slurm", "etc", "slurm.conf"))


def _cluster_up() -> bool:
    if not shutil.which("sinfo") or not os.path.isfile(CONF):
        return False
    try:
        out = subprocess.run(["sinfo", "-h", "-o", "%a"], capture_output=True, text=True, timeout=10,
                             env=dict(os.environ, SLURM_CONF=CONF))
    except (OSError, subprocess.SubprocessError):
        return False
    return out.returncode == 0 and "up" in out.stdout


pytestmark = pytest.mark.skipif(not _cluster_up(), reason="no SLURM cluster: run ../shared/tools/local-slurm/start.sh")
pytest.importorskip("hydra_plugins.hydra_submitit_launcher", reason="the slurm extra is not installed")

SLURM = ["hydra/launcher=slurm", "hydra.launcher.partition=debug", "hydra.launcher.cpus_per_task=1",
         "hydra.launcher.mem_gb=1", "hydra.launcher.timeout_min=60"]
ENV = {"SLURM_CONF": CONF}


def _sacct_states():
    out = subprocess.run(["sacct", "-n", "-X", "-P", "--format=JobID,State"], capture_output=True, text=True,
                         env=dict(os.environ, **ENV), check=True).stdout
    return dict(line.split("|", 1) for line in out.splitlines() if "|" in line)  # "CANCELLED by 0" has a space


def test_sweep_runs_as_a_job_array_and_ends_with_its_report(workdir):
    cli(["-m", *SLURM, "algo=sac,discor_sac", "seed=0,1"] + TINY + ["trainer.total_steps=200"], workdir, env=ENV)
    dirs = run_dirs(workdir)
    infos = [json.loads((d / "run.json").read_text()) for d in dirs]
    assert len(dirs) == 4 and all(i["status"] == "finished" for i in infos)
    arrays = {i["slurm_array_job_id"] for i in infos}
    assert len(arrays) == 1 and sorted(i["slurm_array_task_id"] for i in infos) == ["0", "1", "2", "3"]
    array, states = arrays.pop(), _sacct_states()
    assert [states[f"{array}_{k}"] for k in range(4)] == ["COMPLETED"] * 4
    (index,) = Path(workdir, "results", "sweeps").glob("*/report/index.html")
    assert index.read_text().count('class="run"') == 4


# scontrol requeue: SLURM's pre-emption path (SIGTERM, then the job is queued again);
# USR2: the time-limit warning submitit asks SLURM for, on which submitit requeues the job.
INTERRUPTIONS = {"preemption": (["scontrol", "requeue"], "SIGTERM"),
                 "time_limit_signal": (["scancel", "--signal=USR2"], "SIGUSR2")}


LONG = TINY + ["trainer.total_steps=2500", "trainer.checkpoint_every=100", "trainer.eval_every=500"]


@pytest.fixture(scope="module")
def uninterrupted_eval(tmp_path_factory):
    """eval.csv of the seed-4 run, never interrupted, on this machine (shared by the tests)."""
    ref = tmp_path_factory.mktemp("ref")
    cli(LONG + ["seed=4"], ref)
    (ref_dir,) = run_dirs(ref)
    return (ref_dir / "eval.csv").read_text()


@pytest.mark.parametrize("how", list(INTERRUPTIONS))
def test_interrupted_job_is_requeued_and_resumes_exactly(workdir, uninterrupted_eval, how):
    args = LONG + ["seed=4"]
    # Pre-emption also checks that the wandb run (offline) continues under its id.
    logger = ["logger=wandb"] if how == "preemption" and importlib.util.find_spec("wandb") else []
    launcher = subprocess.Popen([sys.executable, "-m", "discor_platform", "-m", *SLURM, *args, *logger], cwd=workdir,
                                env=dict(os.environ, **ENV), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                text=True)
    t0 = time.time()
    while not glob.glob(str(Path(workdir, "results", "runs", "**", "checkpoints", "step_*", "COMPLETE")),
                        recursive=True):
        assert time.time() - t0 < 120 and launcher.poll() is None, "the job never checkpointed"
        time.sleep(0.3)
    (run_dir,) = run_dirs(workdir)
    job = json.loads((run_dir / "run.json").read_text())["slurm_job_id"]
    command, signal_name = INTERRUPTIONS[how]
    subprocess.run([*command, job], env=dict(os.environ, **ENV), check=True)
    out, _ = launcher.communicate(timeout=180)
    assert launcher.returncode == 0, out[-3000:]
    info = json.loads((run_dir / "run.json").read_text())
    assert info["status"] == "finished" and info["slurm_restart_count"] >= 1 and info["starts"] >= 2
    assert info["interrupted"]["signal"] == signal_name
    if logger:  # one offline folder per start, every one under the run's single wandb id
        folders = list((run_dir / "wandb").glob("offline-run-*"))
        assert len(folders) == info["starts"] and {f.name.rsplit("-", 1)[1] for f in folders} == {info["wandb_run_id"]}
    assert (run_dir / "eval.csv").read_text() == uninterrupted_eval


def test_a_failing_job_is_reported_failed_and_not_requeued(workdir):
    # Passes validation and the memory bound (its rewards array is 90% of this machine's memory),
    # then cannot allocate its replay's observations (3 floats a row, 2.7x the memory): a real failure.
    from discor_platform.config.memory import host_memory

    rows = int(host_memory() * 0.9) // 4
    proc = cli(["-m", *SLURM] + TINY + [f"algo.replay_size={rows}"], workdir, env=ENV, check=False)
    assert proc.returncode != 0
    (run_dir,) = run_dirs(workdir)
    info = json.loads((run_dir / "run.json").read_text())
    assert info["status"] == "failed" and "MemoryError" in info["error"]
    assert info["slurm_restart_count"] == 0 and info["starts"] == 1


def test_runs_share_an_array_task_and_a_requeued_pack_resumes_and_runs_the_rest(workdir, uninterrupted_eval):
    """hydra.launcher.runs_per_job=2: two runs in one array task, requeued (pre-empted) while
    the first runs: the requeued task resumes the first exactly and then runs the second."""
    launcher = subprocess.Popen([sys.executable, "-m", "discor_platform", "-m", *SLURM, "hydra.launcher.runs_per_job=2",
                                 *LONG, "seed=4,5"], cwd=workdir, env=dict(os.environ, **ENV),
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    t0 = time.time()
    while not glob.glob(str(Path(workdir, "results", "runs", "**", "checkpoints", "step_*", "COMPLETE")),
                        recursive=True):
        assert time.time() - t0 < 120 and launcher.poll() is None, "the job never checkpointed"
        time.sleep(0.3)
    (first,) = run_dirs(workdir)  # the pack's first run is running, its second not started
    job = json.loads((first / "run.json").read_text())["slurm_job_id"]
    subprocess.run(["scontrol", "requeue", job], env=dict(os.environ, **ENV), check=True)
    out, _ = launcher.communicate(timeout=240)
    assert launcher.returncode == 0, out[-3000:]
    infos = {d.name: json.loads((d / "run.json").read_text()) for d in run_dirs(workdir)}
    assert set(infos) == {"seed4", "seed5"} and all(i["status"] == "finished" for i in infos.values())
    assert infos["seed4"]["starts"] >= 2 and infos["seed4"]["interrupted"]["signal"] == "SIGTERM"
    assert infos["seed5"]["starts"] == 1  # started only after the requeue
    (job_id,) = {i["slurm_job_id"] for i in infos.values()}  # one SLURM job ran both runs
    assert _sacct_states()[job_id] == "COMPLETED"
    (index,) = Path(workdir, "results", "sweeps").glob("*/report/index.html")
    assert index.read_text().count('class="run"') == 2
    assert (first / "eval.csv").read_text() == uninterrupted_eval


def test_wait_false_returns_after_submitting_and_the_report_runs_later(workdir):
    proc = cli(["-m", *SLURM, "hydra.launcher.wait=false", "seed=0,1"] + TINY + ["trainer.total_steps=200"],
               workdir, env=ENV)
    assert "not waiting" in proc.stdout
    command = proc.stdout.split("When they finish: ")[1].split()  # the report command it printed
    assert not list(Path(workdir, "results", "sweeps").glob("*/report/index.html"))
    t0 = time.time()
    while len([d for d in run_dirs(workdir)
               if json.loads((d / "run.json").read_text()).get("status") == "finished"]) < 2:
        assert time.time() - t0 < 120, "the submitted jobs did not finish"
        time.sleep(0.5)
    subprocess.run([sys.executable, *command[1:]], cwd=workdir, check=True, capture_output=True)
    (index,) = Path(workdir, "results", "sweeps").glob("*/report/index.html")
    assert index.read_text().count('class="run"') == 2


def test_a_job_that_can_never_start_is_cancelled_with_one_line(workdir):
    """4 CPUs per task on the local cluster's 2-CPU node: SLURM says PartitionConfig, for ever."""
    import time

    args = ["-m", *[a for a in SLURM if not a.startswith("hydra.launcher.cpus_per_task")],
            "hydra.launcher.cpus_per_task=4", "seed=0,1"] + TINY + ["trainer.total_steps=200"]
    t0 = time.time()
    proc = cli(args, workdir, env=ENV, check=False, timeout=180)
    assert proc.returncode == 2, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if "discor_platform: error" in ln]
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert "can never start" in lines[0] and "hydra.launcher.cpus_per_task" in lines[0] and "CPUs" in lines[0]
    assert time.time() - t0 < 120
    queued = subprocess.run(["squeue", "-h", "-o", "%i"], capture_output=True, text=True,
                            env=dict(os.environ, **ENV)).stdout.split()
    assert queued == []  # the array was cancelled, nothing left waiting
