"""The paper's deep-RL presets: each composes and validates for every swept value, states
its paper figure, seeds and cost, and runs end to end in smoke mode (`+debug=smoke`,
narrowed to one run per preset on the command line); smoke runs of MT10 and Pong resume
exactly after a kill."""
import importlib.util
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir

from conftest import cli, run_dirs
from discor_platform.__main__ import config_dir
from discor_platform.config.schema import register
from discor_platform.config.validate import validate
from conftest import _assert_same_tree, _final, _reference_and_killed

register()
NEEDS = {"metaworld_hard6": "metaworld", "mt10": "metaworld", "mt50": "metaworld", "gym": "mujoco",
         "gym_noisy": "mujoco", "atari": "ale_py", "atari_nstep": "ale_py"}
FIGURES = {"metaworld_hard6": "Fig. 6", "mt10": "Fig. 7", "mt50": "Fig. 17", "gym": "Fig. 15",
           "gym_noisy": "Fig. 15", "atari": "Fig. 8", "atari_nstep": "Table 1"}


def _need(preset):
    module = NEEDS[preset]
    if importlib.util.find_spec(module) is None:
        pytest.skip(f"experiment={preset} needs the {module} extra, which is not installed")


def _sweep(name, *extra):
    with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
        cfg = compose("config", overrides=[f"experiment={name}", *extra], return_hydra_config=True)
        params = {k: str(v).split(",") for k, v in cfg.hydra.sweeper.params.items()}
        for key, values in params.items():  # every swept value composes and validates
            for value in values:
                validate(compose("config", overrides=[f"experiment={name}", f"{key}={value}", *extra]))
    return params


@pytest.mark.parametrize("preset", sorted(NEEDS))
def test_every_preset_composes_validates_and_cites_its_figure(preset):
    _need(preset)
    params = _sweep(preset)
    _sweep(preset, "+debug=smoke")
    seeds = [int(s) for s in params["seed"]]
    assert len(seeds) == (3 if preset.startswith("atari") else 4) and all(10 <= s <= 10000 for s in seeds)
    text = (Path(config_dir()) / "experiment" / f"{preset}.yaml").read_text()
    assert FIGURES[preset] in text and "GPU-hours" in text


def test_presets_sweep_the_papers_comparisons():
    if importlib.util.find_spec("metaworld") is None or importlib.util.find_spec("ale_py") is None:
        pytest.skip("needs the metaworld and atari extras")
    hard6 = _sweep("metaworld_hard6")
    assert set(hard6["env"]) == {"stick_pull", "push_wall", "stick_push", "dial_turn", "hammer", "peg_insert_side"}
    assert set(hard6["algo"]) == {"sac", "per_sac", "discor_sac"} == set(_sweep("mt10")["algo"])
    assert set(_sweep("atari")["env"]) == {"pong", "breakout", "asterix"}
    nstep = _sweep("atari_nstep")
    with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
        variants = {v: compose("config", overrides=["experiment=atari_nstep", f"+variant={v}"]).algo
                    for v in nstep["+variant"]}
        noisy = compose("config", overrides=["experiment=gym_noisy"])
        mt10 = compose("config", overrides=["experiment=mt10"])
    assert {(a.weighting.name, a.n_step) for a in variants.values()} == {("uniform", 3), ("discor", 1), ("discor", 3)}
    assert noisy.env.reward_noise_std == 1.0
    assert mt10.algo.hidden_sizes == [160] * 8 and mt10.env.num_envs == 10 and mt10.algo.task_balanced


# One run of each preset, narrowed on the command line; two at a time (one thread each).
SMOKE = {
    "metaworld_hard6": ["env=stick_pull", "algo=discor_sac"],
    "mt10": ["algo=discor_sac"],
    "mt50": ["algo=per_sac"],
    "gym": ["env=walker2d", "algo=per_sac"],
    "gym_noisy": ["env=halfcheetah", "algo=sac"],
    "atari": ["env=breakout", "algo=discor_dqn"],
    "atari_nstep": ["env=pong", "+variant=discor_dqn_3step"],
}


def test_every_preset_runs_end_to_end_in_smoke_mode(tmp_path):
    presets = [p for p in SMOKE if importlib.util.find_spec(NEEDS[p]) is not None]
    if len(presets) < len(SMOKE):
        pytest.skip(f"extras missing for {sorted(set(SMOKE) - set(presets))}")

    def one(preset):
        cwd = tmp_path / preset
        cwd.mkdir()
        proc = cli([f"experiment={preset}", "+debug=smoke", *SMOKE[preset], "seed=402"], cwd, timeout=600)
        return cwd, proc

    with ThreadPoolExecutor(2) as pool:
        results = dict(zip(presets, pool.map(one, presets)))
    for preset, (cwd, proc) in results.items():
        (run,) = run_dirs(cwd)
        assert f"runs/{preset}/" in run.as_posix()
        rows = (run / "eval.csv").read_text().splitlines()
        per_eval = {"mt10": 11, "mt50": 51}.get(preset, 1)  # tasks (+ their mean row)
        assert len(rows) == 1 + 3 * per_eval, preset  # evaluations at steps 0, 200, 400
        assert list(cwd.glob("results/sweeps/*/report/index.html")), f"{preset}: no report"


def test_mt10_smoke_run_killed_at_a_random_point_resumes_exactly(tmp_path):
    _need("mt10")
    args = ["experiment=mt10", "+debug=smoke", "algo=discor_sac", "seed=402", "hydra.mode=RUN",
            "trainer.total_steps=1500", "trainer.checkpoint_every=300", "trainer.eval_every=500"]
    ref, run = _reference_and_killed(tmp_path, args, max_delay=2.0)
    _assert_same_tree(_final(run)[1]["agent"], _final(ref)[1]["agent"])
    _assert_same_tree(_final(run)[1]["replay"], _final(ref)[1]["replay"], "replay")
    assert list(run.glob("metaworld_MT10_seed402_tasks.pkl"))


@pytest.mark.parametrize("replay", ["host", pytest.param("device", marks=pytest.mark.slow)])
def test_pong_smoke_run_killed_at_a_random_point_resumes_exactly(tmp_path, replay):
    """Also with the frame replay mirrored on the learner's device (replay/device_frames.py)."""
    _need("atari")
    args = ["experiment=atari", "+debug=smoke", "env=pong", "algo=discor_dqn", "seed=402", "hydra.mode=RUN",
            "trainer.total_steps=700", "trainer.checkpoint_every=150", "trainer.eval_every=350",
            "env.max_episode_steps=200", f"replay_device={replay}"]
    ref, run = _reference_and_killed(tmp_path, args, max_delay=2.0)
    for key in ("agent", "weighting", "replay"):
        _assert_same_tree(_final(run)[1][key], _final(ref)[1][key], key)
    assert ("device_generator" in _final(run)[1]["replay"]) == (replay == "device")


@pytest.mark.slow  # the fused-seed form of test_fused_seeds' check, on MT10
def test_mt10_seeds_trained_together_are_ordinary_mt10_runs(tmp_path):
    """seeds= on a multi-task suite: each seed writes the run a single MT10 run writes (one
    eval row per task and their mean, per-task temperatures in a single run's shape)."""
    _need("mt10")
    args = ["experiment=mt10", "+debug=smoke", "algo=discor_sac", "hydra.mode=RUN"]
    out = cli(args + ["seeds=[402,403]"], tmp_path, timeout=600).stdout
    assert "training seeds [402, 403] together" in out
    runs = run_dirs(tmp_path)
    assert [r.name for r in runs] == ["seed402", "seed403"]
    alphas = []
    for run in runs:
        assert len((run / "eval.csv").read_text().splitlines()) == 1 + 3 * 11  # steps 0, 200, 400
        step, state = _final(run)
        assert step == 400 and state["agent"]["log_alpha"].shape == (10,)
        assert state["agent"]["alpha_opt"]["state"][0]["exp_avg"].shape == (10,)
        alphas.append(state["agent"]["log_alpha"])
    assert not torch.equal(*alphas), "two seeds, two runs"
    # a single-seed command finds that seed's run
    assert "already finished" in cli(args + ["seed=403"], tmp_path).stdout


@pytest.mark.slow  # fused-seed resume (test_fused_seeds) and MT10 resume (above) in one
def test_mt10_seeds_together_killed_at_a_random_point_resume_exactly(tmp_path):
    """A two-seed MT10 group (per-task temperatures stacked [2, 10]) SIGKILLed after a
    checkpoint resumes as the uninterrupted group: every seed's logs, agent, DisCor state
    and per-task replay rings."""
    _need("mt10")
    from test_fused_seeds import killed_pair_resumes_exactly

    args = ["experiment=mt10", "+debug=smoke", "algo=discor_sac", "seeds=[402,403]", "hydra.mode=RUN",
            "trainer.total_steps=1500", "trainer.checkpoint_every=300", "trainer.eval_every=500"]
    killed_pair_resumes_exactly(tmp_path, args, ["seed402", "seed403"], "actor")
