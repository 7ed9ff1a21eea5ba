"""Env suites: smoke runs of MetaWorld and MuJoCo through the real CLI, reward noise,
per-episode seeding (the basis of exact resume)."""
import csv

import numpy as np
import pytest
from omegaconf import OmegaConf

from conftest import TINY, cli, run_dirs
from discor_platform.envs import make_env
from discor_platform.streams import episode_seed


def _env_cfg(**kw):
    base = dict(name="pendulum", suite="classic", id="Pendulum-v1", task=None, action_type="continuous",
                num_envs=1, max_episode_steps=None, reward_noise_std=0.0)
    return OmegaConf.create({**base, **kw})


def _rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def test_reward_noise_trains_on_noisy_reward_and_keeps_the_clean_one():
    env = make_env(_env_cfg(reward_noise_std=1.0), 0, train=True)
    env.reset(seed=3)
    diffs = []
    for _ in range(200):
        _, r, _, _, info = env.step(env.action_space.sample())
        diffs.append(r - info["clean_reward"])
    diffs = np.array(diffs)
    assert abs(diffs.mean()) < 0.25 and 0.8 < diffs.std() < 1.2  # N(0, 1)
    eval_env = make_env(_env_cfg(reward_noise_std=1.0), 0, train=False)
    eval_env.reset(seed=3)
    assert "clean_reward" not in eval_env.step(eval_env.action_space.sample())[4]  # evaluation is clean


def test_episode_seeds_are_distinct_and_stable():
    seeds = {episode_seed(0, 0, i, k) for i in range(4) for k in range(50)}
    assert len(seeds) == 200
    assert episode_seed(0, 0, 1, 2) == episode_seed(0, 0, 1, 2) != episode_seed(1, 0, 1, 2)


def _replay(env, seed, actions):
    obs = [env.reset(seed=seed)[0]]
    obs += [env.step(a)[0] for a in actions]
    return np.array(obs)


@pytest.mark.parametrize("kw", [dict(), dict(name="hammer", suite="metaworld", id="Meta-World/MT1", task="hammer-v3")],
                         ids=["pendulum", "metaworld"])
def test_an_episode_is_a_function_of_its_seed_and_actions(kw):
    if kw.get("suite") == "metaworld":
        pytest.importorskip("metaworld", reason="the metaworld extra is not installed")
    env = make_env(_env_cfg(**kw), 0, train=True)
    actions = np.random.default_rng(0).uniform(-1, 1, (30, env.action_space.shape[0])).astype(np.float32)
    first = _replay(env, 11, actions)
    _replay(env, 12, actions[:10])           # another episode in between
    again = _replay(env, 11, actions)
    fresh = _replay(make_env(_env_cfg(**kw), 0, train=True), 11, actions)
    np.testing.assert_array_equal(first, again)
    np.testing.assert_array_equal(first, fresh)


def test_a_metaworld_env_steps_without_gymnasiums_checker_warnings():
    import warnings

    pytest.importorskip("metaworld", reason="the metaworld extra is not installed")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env = make_env(_env_cfg(name="hammer", suite="metaworld", id="Meta-World/MT1", task="hammer-v3"), 0, train=True)
        env.reset(seed=0)
        env.step(env.action_space.sample())
    assert [str(w.message) for w in caught if "passive_env_checker" in w.filename] == []


def test_metaworld_smoke_run_logs_success(workdir):
    pytest.importorskip("metaworld", reason="the metaworld extra is not installed")
    cli(TINY + ["env=hammer", "trainer.total_steps=400", "trainer.eval_every=200"], workdir)
    (run_dir,) = run_dirs(workdir)
    rows = _rows(run_dir / "eval.csv")
    assert [r["step"] for r in rows] == ["0", "200", "400"]
    assert all(r["task"] == "hammer-v3" and r["success_rate"] in ("0.0", "1.0") for r in rows)


@pytest.mark.parametrize("env", ["halfcheetah", "hopper"])
def test_mujoco_smoke_run_with_reward_noise(workdir, env):
    pytest.importorskip("mujoco", reason="the mujoco extra is not installed")
    cli(TINY + [f"env={env}", "env.reward_noise_std=1.0", "env.num_envs=2"], workdir)
    (run_dir,) = run_dirs(workdir)
    rows = _rows(run_dir / "eval.csv")
    assert len(rows) == 3 and all(r["success_rate"] == "" for r in rows)
    train = _rows(run_dir / "train.csv")
    assert float(train[-1]["critic_loss"]) > 0


def test_local_sweep_writes_one_run_dir_per_seed(workdir):
    cli(["-m", "seed=0,1"] + TINY + ["trainer.total_steps=200"], workdir)
    dirs = run_dirs(workdir)
    assert [d.name for d in dirs] == ["seed0", "seed1"]
    assert dirs[0].parent == dirs[1].parent
    assert all((d / ".hydra" / "config.yaml").exists() and (d / "eval.csv").exists() for d in dirs)
    # Re-running the sweep resumes/skips each job instead of starting over.
    out = cli(["-m", "seed=0,1"] + TINY + ["trainer.total_steps=200"], workdir).stdout
    assert out.count("already finished") == 2


def test_local_parallel_sweep_gives_each_job_its_share_of_the_cores(workdir):
    import json
    import os

    pytest.importorskip("hydra_plugins.hydra_joblib_launcher", reason="the slurm extra is not installed")
    cli(["-m", "hydra/launcher=local_parallel", "hydra.launcher.n_jobs=2", "seed=0,1"] + TINY[:2] +
        ["trainer.total_steps=200"], workdir)
    dirs = run_dirs(workdir)
    assert len(dirs) == 2
    share = max(1, (os.cpu_count() or 1) // 2)
    assert all(json.loads((d / "run.json").read_text())["torch_threads"] == share for d in dirs)


def test_killing_a_local_sweep_stops_its_jobs_each_at_a_checkpoint(workdir):
    """loky's workers outlive their sweep's process; each job watches its parent (sweep_parent.py)."""
    import json
    import signal
    import time
    from pathlib import Path

    from conftest import _start

    pytest.importorskip("hydra_plugins.hydra_joblib_launcher", reason="the slurm extra is not installed")
    args = ["-m", "hydra/launcher=local_parallel", "hydra.launcher.n_jobs=2", "seed=0,1"] + TINY[:2] + [
        "trainer.total_steps=50000", "trainer.checkpoint_every=100", "trainer.eval_every=100000"]
    sweep = _start(workdir, args)
    deadline = time.time() + 120
    while len({c.parents[2] for c in workdir.rglob("checkpoints/step_*/COMPLETE")}) < 2 and time.time() < deadline:
        time.sleep(0.1)
    workers = [int(p) for p in Path(f"/proc/{sweep.pid}/task/{sweep.pid}/children").read_text().split()]
    workers = [w for w in workers if "LokyProcess" in Path(f"/proc/{w}/cmdline").read_text()]
    assert len(workers) == 2, workers
    sweep.send_signal(signal.SIGTERM)
    sweep.communicate(timeout=60)
    deadline = time.time() + 30
    while any(Path(f"/proc/{w}").exists() for w in workers) and time.time() < deadline:
        time.sleep(0.2)
    assert not any(Path(f"/proc/{w}").exists() for w in workers), "a job kept training after its sweep was gone"
    dirs = run_dirs(workdir)
    infos = [json.loads((d / "run.json").read_text()) for d in dirs]
    assert len(dirs) == 2 and all(i["interrupted"]["signal"] == "SIGTERM" for i in infos), infos
    for d, info in zip(dirs, infos):  # stopped as at SIGTERM: a checkpoint at the step it stopped, to resume from
        step = info["interrupted"]["step"]
        assert 0 < step < 50000 and (d / "checkpoints" / f"step_{step:012d}" / "COMPLETE").is_file(), \
            sorted(p.name for p in (d / "checkpoints").iterdir())
