"""Determinism and exact resume: a run killed at any point and re-run ends with the same
metrics and parameters as one never killed (CPU, same seed)."""
import os
import random
import signal
import subprocess
import sys
import time

import pytest

from conftest import (TINY, _assert_same_tree, _final, _reference_and_killed, _start, _train_rows,  # noqa: F401
                      _wait_for_checkpoint, cli, run_dirs)
from discor_platform.config import history

ARGS = TINY + ["trainer.total_steps=1200", "trainer.eval_every=300", "trainer.checkpoint_every=100",
               "trainer.warmup_steps=100", "trainer.eval_episodes=2", "env.num_envs=2",
               "env.reward_noise_std=0.5", "seed=7"]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    cwd = tmp_path_factory.mktemp("reference")
    cli(ARGS, cwd)
    (run_dir,) = run_dirs(cwd)
    return run_dir


def test_same_seed_same_eval_csv(reference, tmp_path):
    cli(ARGS, tmp_path)
    (run_dir,) = run_dirs(tmp_path)
    assert (run_dir / "eval.csv").read_text() == (reference / "eval.csv").read_text()
    _assert_same_tree(_final(run_dir)[1]["agent"], _final(reference)[1]["agent"])


@pytest.mark.parametrize("attempt", [0, pytest.param(1, marks=pytest.mark.slow)])
def test_sigkill_at_a_random_point_then_resume_is_exact(reference, tmp_path, attempt):
    proc = _start(tmp_path, ARGS)
    _wait_for_checkpoint(tmp_path, proc)
    delay = random.uniform(0.0, 2.0)
    time.sleep(delay)
    assert proc.poll() is None, "the run ended before the kill: make it longer"
    proc.kill()
    proc.communicate()
    (run_dir,) = run_dirs(tmp_path)
    out = cli(ARGS, tmp_path).stdout
    assert "resuming" in out, f"delay {delay:.2f}s: {out}"
    assert (run_dir / "eval.csv").read_text() == (reference / "eval.csv").read_text(), f"delay {delay:.2f}s"
    assert _train_rows(run_dir) == _train_rows(reference)
    step, state = _final(run_dir)
    ref_step, ref_state = _final(reference)
    assert step == ref_step == 1200
    _assert_same_tree(state["agent"], ref_state["agent"])
    _assert_same_tree(state["replay"], ref_state["replay"], "replay")


def test_sigterm_checkpoints_and_resumes(reference, tmp_path):
    proc = _start(tmp_path, ARGS)
    _wait_for_checkpoint(tmp_path, proc)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    if proc.returncode == 0:
        pytest.skip("the run finished before the signal arrived")  # a fast machine; nothing to test
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "re-run the same command to resume" in err
    (run_dir,) = run_dirs(tmp_path)
    import json
    info = json.loads((run_dir / "run.json").read_text())
    assert info["status"] == "running" and info["interrupted"]["signal"] == "SIGTERM"
    stopped_at = int(info["interrupted"]["step"])
    # the window cut by the signal is logged (a partial row at the stop) ...
    assert int(_train_rows(run_dir)[-1]["step"]) == stopped_at
    cli(ARGS, tmp_path)
    assert (run_dir / "eval.csv").read_text() == (reference / "eval.csv").read_text()
    assert _train_rows(run_dir) == _train_rows(reference)  # ... and replaced by the whole window on resume
    assert json.loads((run_dir / "run.json").read_text())["status"] == "finished"


def test_finished_run_is_a_noop_and_other_configs_are_refused(reference, tmp_path):
    cwd = reference.parents[5]  # the reference's working directory
    before = {p: p.stat().st_mtime_ns for p in reference.rglob("*") if p.is_file()}
    out = cli(ARGS, cwd).stdout
    assert "already finished, nothing to do" in out
    # A different configuration pointed at the same directory is refused, files untouched.
    proc = cli(ARGS + ["trainer.total_steps=1300", f"hydra.run.dir={reference}"], cwd, check=False)
    assert proc.returncode == 2
    assert "was made by a different configuration (trainer.total_steps: 1200 -> 1300)" in proc.stderr
    assert "Traceback" not in proc.stderr
    after = {p: p.stat().st_mtime_ns for p in reference.rglob("*") if p.is_file()}
    assert before == after  # nothing written, not even a log file


def test_a_run_saved_before_newer_config_keys_still_resumes(reference, tmp_path):
    """A run directory written before precision / compile / replay_device existed is the
    same configuration as today's defaults, not a different one."""
    import shutil

    import yaml

    old = tmp_path / "old_run"
    shutil.copytree(reference, old)
    saved = yaml.safe_load((old / ".hydra" / "config.yaml").read_text())
    for key in history.ADDED_LATER:
        *parents, leaf = key.split(".")
        node = saved
        for part in parents:
            node = node.get(part, {})
        if parents and leaf not in node:
            continue  # a key of another configuration (algo.weighting.exact_base: DisCor only)
        assert leaf in node
        del node[leaf]
    saved["algo"]["tau"] = saved["algo"].pop("target_update_rate")  # its name before the rename
    (old / ".hydra" / "config.yaml").write_text(yaml.safe_dump(saved))
    out = cli(ARGS + [f"hydra.run.dir={old}"], tmp_path).stdout
    assert "already finished, nothing to do" in out
    proc = cli(ARGS + ["precision=bf16", f"hydra.run.dir={old}"], tmp_path, check=False)
    assert proc.returncode == 2 and "(precision: 'fp32' -> 'bf16')" in proc.stderr
    saved["algo"]["tau"] = 0.01  # the same knob under its old name, another value: a different configuration
    (old / ".hydra" / "config.yaml").write_text(yaml.safe_dump(saved))
    proc = cli(ARGS + [f"hydra.run.dir={old}"], tmp_path, check=False)
    assert proc.returncode == 2 and "(algo.target_update_rate: 0.01 -> 0.005)" in proc.stderr


def test_metaworld_run_killed_mid_episode_resumes_exactly(tmp_path):
    """MetaWorld state (goal, objects, time limit) is rebuilt by replaying the episode."""
    pytest.importorskip("metaworld", reason="the metaworld extra is not installed")
    args = TINY + ["env=hammer", "trainer.total_steps=700", "trainer.eval_every=350", "trainer.checkpoint_every=130",
                   "trainer.warmup_steps=100", "seed=5"]
    ref, run = _reference_and_killed(tmp_path, args, max_delay=1.0)
    _assert_same_tree(_final(run)[1]["agent"], _final(ref)[1]["agent"])


DQN_ARGS = TINY + ["env=cartpole", "algo=discor_dqn", "trainer.total_steps=1600", "trainer.eval_every=400",
                   "trainer.checkpoint_every=100", "trainer.warmup_steps=100", "trainer.updates_per_step=0.5",
                   "trainer.eval_episodes=2", "algo.target_update_period=50", "algo.n_step=3", "env.num_envs=2",
                   "algo.eps_decay_steps=500", "seed=3"]


@pytest.mark.parametrize("args", [ARGS + ["algo=per_sac"], DQN_ARGS, pytest.param(
    ARGS + ["algo=per_sac", "replay_device=device"], marks=pytest.mark.slow)],
                         ids=["per_sac", "discor_dqn_nstep", "per_sac_device_replay"])
def test_weighting_state_resumes_exactly(tmp_path, args):
    """Priorities and beta (PER); error models, their targets and optimiser, temperatures (DisCor);
    n-step queues and fractional update schedules; replay and priorities on the device with
    the device's generator."""
    ref, run = _reference_and_killed(tmp_path, args, max_delay=1.5)
    state, ref_state = _final(run)[1], _final(ref)[1]
    assert ref_state["weighting"], "the weighting has state to restore"
    assert ("device_generator" in ref_state["replay"]) == ("replay_device=device" in args)
    for key in ("agent", "weighting", "replay"):
        _assert_same_tree(state[key], ref_state[key], key)


@pytest.mark.parametrize("damage", [pytest.param("garbage,line,@@@\n", marks=pytest.mark.slow), "90",
                                    "1\udcff0,2\n"], ids=["garbage", "torn", "not_utf8"])
def test_a_damaged_log_line_is_dropped_on_resume_and_the_run_ends_identical(reference, tmp_path, damage):
    proc = _start(tmp_path, ARGS)
    _wait_for_checkpoint(tmp_path, proc)
    proc.kill()
    proc.communicate()
    (run_dir,) = run_dirs(tmp_path)
    for name in ("eval.csv", "train.csv"):  # a garbage row, a line torn by a crash mid-write, a byte not UTF-8
        with open(run_dir / name, "a", encoding="utf-8", errors="surrogateescape") as f:
            f.write(damage)  # "\udcff": the byte 0xff
    proc = subprocess.run([sys.executable, "-m", "discor_platform", *ARGS], cwd=tmp_path, capture_output=True,
                          text=True, env=dict(os.environ, WANDB_MODE="offline"), timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    warnings = [ln for ln in proc.stderr.splitlines() if "dropped on resume" in ln]
    assert len(warnings) == 2 and all("line" in w for w in warnings), proc.stderr
    assert (run_dir / "eval.csv").read_text() == (reference / "eval.csv").read_text()
    assert _train_rows(run_dir) == _train_rows(reference)


def test_an_exact_fqi_run_saved_with_its_old_keys_still_resumes(tmp_path):
    """Exact FQI's entropy weight was ``soft_temperature`` and its schema carried the replay
    keys it never used (batch_size, ...): such a run is the same configuration today."""
    import yaml

    args = ["env=cliffwalk", "algo=fqi", "trainer=exact", "trainer.total_steps=3", "algo.hidden_sizes=[16]",
            "algo.alpha=0.1", "threads=1", "seed=0", "hydra.run.dir=run"]
    cli(args, tmp_path)
    config = tmp_path / "run" / ".hydra" / "config.yaml"
    saved = yaml.safe_load(config.read_text())
    saved["algo"]["soft_temperature"] = saved["algo"].pop("alpha")
    saved["algo"].update(batch_size=128, replay_size=1_000_000, n_step=1, task_balanced=False, frame_slack=0.0625)
    config.write_text(yaml.safe_dump(saved))
    assert "already finished, nothing to do" in cli(args, tmp_path).stdout
    saved["algo"]["soft_temperature"] = 0.01  # the old name with another value: another configuration
    config.write_text(yaml.safe_dump(saved))
    proc = cli(args, tmp_path, check=False)
    assert proc.returncode == 2 and "(algo.alpha: 0.01 -> 0.1)" in proc.stderr


def test_a_resume_that_would_change_a_logs_columns_is_refused_and_a_finished_run_is_not(reference, tmp_path):
    """trainer.mc_value_error is no part of a run's identity, but it decides eval.csv's mc_* columns."""
    proc = _start(tmp_path, ARGS)
    _wait_for_checkpoint(tmp_path, proc)
    assert proc.poll() is None, "the run ended before the kill: make it longer"
    proc.kill()
    proc.communicate()
    (run_dir,) = run_dirs(tmp_path)
    before = {p: p.read_bytes() for p in run_dir.rglob("*") if p.is_file()}
    out = cli(ARGS + ["trainer.mc_value_error=false"], tmp_path, check=False)
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert (f"discor_platform: error: {run_dir} was made with trainer.mc_value_error=true, which decides the columns "
            "of its eval.csv; resume it with trainer.mc_value_error=true") in out.stderr
    assert {p: p.read_bytes() for p in run_dir.rglob("*") if p.is_file()} == before
    cli(ARGS, tmp_path)  # the run's own value resumes it, to the uninterrupted run's log
    assert (run_dir / "eval.csv").read_text() == (reference / "eval.csv").read_text()
    done = cli(ARGS + ["trainer.mc_value_error=false"], tmp_path)  # finished: nothing will be written
    assert "already finished, nothing to do" in done.stdout
