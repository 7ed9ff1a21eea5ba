"""One process per run directory (run_lock.py): a second one is refused before it writes,
and a killed holder's lock goes with it."""
import json
import time

from conftest import TINY, cli, run_dirs
from conftest import _start, _wait_for_checkpoint

LONG = TINY + ["trainer.total_steps=100000", "trainer.checkpoint_every=100"]


def _snapshot(run):
    return {p: p.stat().st_mtime_ns for p in (run / ".hydra").iterdir()}, json.loads((run / "run.json").read_text())


def _started_again(run, last_start, proc, timeout=60):
    """Did ``proc`` get past the lock and start the run (a new last_start in run.json)?"""
    t0 = time.time()
    while time.time() - t0 < timeout and proc.poll() is None:
        if json.loads((run / "run.json").read_text()).get("last_start") != last_start:
            return True
        time.sleep(0.2)
    return False


def _refused_then_resumes(tmp_path, live_args, second_args, run_name):
    proc = _start(tmp_path, live_args)
    try:
        _wait_for_checkpoint(tmp_path, proc)
        run = next(r for r in run_dirs(tmp_path) if r.name == run_name)
        hydra_files, info = _snapshot(run)
        res = cli(second_args, tmp_path, check=False)
        assert res.returncode == 2 and "Traceback" not in res.stderr
        assert f"{run} is in use: pid {proc.pid} on " in res.stderr, res.stderr
        # it wrote nothing: the live run's .hydra files and its start record are as they were
        files_after, info_after = _snapshot(run)
        assert files_after == hydra_files and info_after["last_start"] == info["last_start"]
    finally:
        proc.kill()  # SIGKILL: the kernel releases the lock
        proc.communicate()
    again = _start(tmp_path, second_args)
    try:
        assert _started_again(run, info["last_start"], again), again.communicate()
    finally:
        again.kill()
        again.communicate()


def test_a_run_dir_in_use_is_refused_and_resumes_once_its_process_is_killed(tmp_path):
    _refused_then_resumes(tmp_path, LONG, LONG, "seed0")


def test_a_seed_trained_in_a_group_is_refused_to_a_single_run(tmp_path):
    _refused_then_resumes(tmp_path, LONG + ["seeds=[3,4]"], LONG + ["seed=4"], "seed4")
