"""Inputs that trained NaNs, hung or failed with a traceback: each refused in one line by the
CLI before anything is written (robustness survey, round 2)."""
import pytest

from conftest import cli

REFUSED = {
    "algo.actor_lr=inf": "algo.actor_lr=inf is not a finite number",
    "algo.critic_lr=1e400": "algo.critic_lr=inf is not a finite number",
    "algo.alpha_lr=inf": "algo.alpha_lr=inf is not a finite number",
    "algo.init_alpha=inf": "algo.init_alpha=inf is not a finite number",
    "algo.target_entropy=nan": "algo.target_entropy=nan is not a finite number",
    "env.reward_noise_std=inf": "env.reward_noise_std=inf is not a finite number",
    "seed=${oc.env:NOPE}": "seed=${oc.env:NOPE} does not resolve",
    "env.task=${oc.env:NOPE}": "env.task=${oc.env:NOPE} does not resolve",
    "algo=dqn env.action_type=discrete":
        "env=pendulum declares action_type=discrete but its action space is continuous",
    # ran uniform and recorded per: the name must be the group's
    "algo.weighting.name=per": "algo.weighting.name=per but algo/weighting=uniform's settings are loaded",
    "algo.name=dqn": "algo.name=dqn but algo=sac's settings are loaded",
    # overflow in torch.manual_seed / torch.set_num_threads
    "seed=18446744073709551616": "seed=18446744073709551616 does not fit a 64-bit integer",
    "threads=99999999999999999999": "threads=99999999999999999999 does not fit a 64-bit integer",
    "threads=5000": "threads must be in [0, 1024]",
    "seed=9223372036854775807 seeds=2": "trains seed 9223372036854775808, which does not fit a 64-bit integer",
    "trainer.total_steps=9223372036854775808": "does not fit a 64-bit integer",
    "env.max_episode_steps=100000000000000000000": "env.max_episode_steps=100000000000000000000 does not fit a 64-bit",
    # more memory than the machine has, before anything is allocated
    "algo.replay_size=1000000000000": "algo.replay_size=1000000000000, algo.hidden_sizes=[32, 32], algo.batch_size=32, "
                                      "1 seed(s) needs at least",
    "algo.hidden_sizes=[100000000000]": "needs at least",
    "seeds=4 algo.replay_size=100000000000": "4 seed(s) needs at least",
    "algo.replay_size=1e12": "bad value for 'algo.replay_size'",
    # wandb refuses these names at its first call, after training began
    "logger=wandb logger.wandb_project=" + "p" * 300: "logger.wandb_project must be 1 to 128 characters",
    "logger=wandb logger.wandb_project=a/b": "without any of / \\ # ? % : (wandb's rule), got 3 characters with /",
    # inconsistent pairs of bounds
    "algo.log_std_min=3": "algo.log_std_min (3.0) must be < algo.log_std_max (2.0)",
    "env=cartpole algo=dqn algo.eps_start=0.1 algo.eps_end=0.5": "algo.eps_end (0.5) must be <= algo.eps_start (0.1)",
    "env=cartpole algo=dqn algo.rms_decay=1": "algo.rms_decay must be in [0, 1)",
    "env=grid16onehot algo=fqi trainer=exact algo.min_project_steps=50 algo.max_project_steps=20":
        "algo.min_project_steps (50) must be in [0, algo.max_project_steps (20)]",
    # a sweep whose one-at-a-time variations pass, and one combination does not
    "-m algo.batch_size=32,300 algo.replay_size=1000000,100": "algo.replay_size (100) must be >= algo.batch_size (300)",
}


@pytest.mark.parametrize("override", list(REFUSED))
def test_refused_in_one_line_before_anything_is_written(workdir, override):
    env = [] if "env=" in override.replace("env.", "") else ["env=pendulum"]
    out = cli([*env, "experiment=smoke", "trainer.total_steps=120", *override.split()], workdir, check=False)
    assert out.returncode != 0
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("discor_platform: error: ") and REFUSED[override] in lines[0], \
        out.stderr
    assert list(workdir.iterdir()) == []  # no run directory, no .hydra, no lock


def test_a_run_that_diverges_stops_as_diverged_and_the_report_lists_it(workdir):
    import json

    from conftest import run_dirs

    args = ["env=pendulum", "algo=sac", "experiment=smoke", "trainer.progress_bar=false", "threads=1",
            "algo.critic_lr=1e30"]  # finite, and the critics blow up within the first log window
    out = cli(args, workdir, check=False)
    assert out.returncode == 1
    said = [line for line in out.stderr.splitlines() if "diverged" in line]
    assert len(said) == 1 and "diverged at step 100: " in said[0] and "is not finite" in said[0], out.stderr
    (run,) = run_dirs(workdir)
    info = json.loads((run / "run.json").read_text())
    assert info["status"] == "diverged" and info["diverged"]["step"] == 100 and info["diverged"]["quantity"]
    again = cli(args, workdir)  # deterministic: it would diverge again, so nothing to do
    assert "run diverged at step 100" in again.stdout and "nothing to do" in again.stdout
    report = cli_report([str(workdir / "results" / "runs"), "--out", str(workdir / "report")])
    assert "1 diverged" in report.stdout
    assert 'id="diverged"' in (workdir / "report" / "index.html").read_text()


def cli_report(args):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "discor_platform.report", *args], capture_output=True, text=True,
                          check=True, timeout=300)


def test_a_config_string_with_mathtext_is_a_plain_label_and_the_report_is_whole(tmp_path):
    import yaml

    from conftest import make_run

    plain = make_run(tmp_path / "runs", seed=0)
    odd = make_run(tmp_path / "runs", seed=1, lr=1e-3)
    for run, task in ((plain, "reach"), (odd, r"$\notacommand{x}$")):
        cfg = yaml.safe_load((run / ".hydra" / "config.yaml").read_text())
        cfg["env"]["task"] = task
        (run / ".hydra" / "config.yaml").write_text(yaml.safe_dump(cfg))
    out = cli_report([str(tmp_path / "runs"), "--out", str(tmp_path / "report")])
    assert "2 runs" in out.stdout and "Traceback" not in out.stderr
    index = (tmp_path / "report" / "index.html").read_text()
    assert r"$\notacommand{x}$" in index  # the name as it is, escaped for HTML (nothing to escape here)


def test_an_evaluation_episode_that_does_not_end_says_so(monkeypatch, capsys):
    """env.max_episode_steps=10**12 on an env that never ends: the first evaluation runs, and says so."""
    import gymnasium as gym
    import numpy as np

    from discor_platform.evaluation import episodes

    class Endless(gym.Env):
        observation_space, action_space = gym.spaces.Box(-1, 1, (1,)), gym.spaces.Box(-1, 1, (1,))

        def reset(self, seed=None, options=None):
            return np.zeros(1, np.float32), {}

        def step(self, action):
            self.steps = getattr(self, "steps", 0) + 1
            return np.zeros(1, np.float32), 0.0, False, self.steps >= 2500, {}

    class Still:
        def act(self, obs, deterministic, step):
            return np.zeros((len(obs), 1), np.float32)

    class Spec:
        tasks, has_success, max_episode_steps = ["endless"], False, 10 ** 12

    monkeypatch.setattr(episodes, "LONG_EPISODE", 1000)
    rows = episodes.EpisodeEvaluator(lambda i: Endless(), Spec(), 0, 1).evaluate(Still(), step=300)
    said = [line for line in capsys.readouterr().err.splitlines() if line]
    assert said == [f"discor_platform: evaluation at step 300: episode 1 of 1 has run {n} steps and not ended "
                    "(env.max_episode_steps=1000000000000)" for n in ("1,000", "2,000")]
    assert rows[0]["return_mean"] == 0.0


def test_a_run_where_no_learning_step_can_happen_says_so(workdir):
    out = cli(["env=pendulum", "experiment=smoke", "trainer.total_steps=150", "trainer.warmup_steps=200",
               "trainer.progress_bar=false", "threads=1"], workdir)
    warned = [line for line in out.stderr.splitlines() if "no learning step will happen" in line]
    assert warned == ["discor_platform: warning: trainer.warmup_steps=200 >= trainer.total_steps=150: no learning step "
                      "will happen and the policy stays the initial one (lower trainer.warmup_steps, or raise "
                      "trainer.total_steps)"], out.stderr
    learns = cli(["env=pendulum", "experiment=smoke", "trainer.total_steps=150", "trainer.progress_bar=false",
                  "threads=1"], workdir)
    assert "no learning step" not in learns.stderr


def test_the_memory_bound_counts_the_rows_a_run_writes_and_the_arrays_it_allocates(monkeypatch):
    from omegaconf import OmegaConf

    from discor_platform.config import memory
    from discor_platform.config.errors import ConfigError

    monkeypatch.setattr(memory, "host_memory", lambda: 16 * 2 ** 30)
    cfg = OmegaConf.create({"seeds": 0, "device": "cpu", "replay_device": "auto", "precision": "fp32",
                            "trainer": {"source": "online", "total_steps": 1_000_000},
                            "env": {"suite": "classic"},
                            "algo": {"replay_size": 10 ** 9, "hidden_sizes": [256, 256], "batch_size": 256,
                                     "frame_slack": 0.0625}})
    # 10^9 rows of capacity, 10^6 written: 24 MB touched, a 4 GB rewards array: fits 16 GiB
    assert memory.estimate(cfg, "cpu")["host"] == 10 ** 6 * 24 + (3 * (256 + 256 + 256 * 256) * 4 + 256 * 512 * 4)
    memory.check_memory(cfg, "cpu")
    cfg.algo.replay_size = 5 * 10 ** 9  # a 20 GB rewards array numpy cannot allocate in 16 GiB
    with pytest.raises(ConfigError, match=r"needs at least 18.6 GiB for one array \(the replay's rewards\)"):
        memory.check_memory(cfg, "cpu")
