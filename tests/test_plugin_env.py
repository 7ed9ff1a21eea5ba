"""An environment added from outside the package: one Python file that registers a gymnasium
env and one yaml under env/ naming its id (``module:Id`` imports the module first), found
through hydra.searchpath and trained, evaluated and reported through the CLI."""
import subprocess
import sys

import pandas as pd

from conftest import cli, plugin, run_dirs

TOY = '''"""A toy environment: reach x = 1 on a line in 20 steps."""
import gymnasium as gym
import numpy as np


class ToyReach(gym.Env):
    observation_space = gym.spaces.Box(-2.0, 2.0, (1,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, seed=None, options=None):
        super().reset(seed=seed)
        self.x = np.array([self.np_random.uniform(-1, 1)], np.float32)
        return self.x.copy(), {}

    def step(self, action):
        self.x = np.clip(self.x + 0.2 * np.asarray(action, np.float32), -2, 2)
        return self.x.copy(), -float(abs(self.x[0] - 1.0)), False, False, {}


gym.register("ToyReach-v0", entry_point=ToyReach, max_episode_steps=20)
'''

YAML = """# the toy env of tests/test_plugin_env.py
defaults:
  - env_schema
  - _self_
name: toy_reach
suite: classic
id: toy_env:ToyReach-v0
"""

TINY = ["algo=sac", "trainer.total_steps=200", "trainer.warmup_steps=100", "trainer.log_every=100",
        "trainer.eval_every=100", "trainer.eval_episodes=2", "algo.hidden_sizes=[16,16]", "algo.batch_size=32",
        "trainer.progress_bar=false", "threads=1"]


def _plugin(tmp_path):
    return plugin(tmp_path, "toy_env", TOY, "env", "toy_reach", YAML)


def test_an_env_from_one_file_and_one_yaml_trains_and_is_reported(tmp_path):
    args, env = _plugin(tmp_path)
    work = tmp_path / "work"
    work.mkdir()
    cli(TINY + args, work, env=env)
    (run,) = run_dirs(work)
    assert run.parts[-3] == "toy_reach" and run.parts[-2].startswith("sac")
    evals = pd.read_csv(run / "eval.csv")
    assert list(evals["step"]) == [0, 100, 200] and (evals["task"] == "toy_reach").all()
    # 20 steps of reward -|x - 1| with x in [-2, 2]: every return lies in [-60, 0]
    assert evals["return_mean"].between(-60, 0).all() and evals["mc_q_abs_error"].notna().all()
    out = subprocess.run([sys.executable, "-m", "discor_platform.report", str(work / "results" / "runs"), "--out",
                          str(tmp_path / "report")], capture_output=True, text=True, check=True)
    assert "1 runs, 0 skipped" in out.stdout
    assert "toy_reach" in (tmp_path / "report" / "index.html").read_text()


def test_an_env_plugin_that_cannot_be_built_is_refused_in_one_line(tmp_path):
    args, env = _plugin(tmp_path)
    for bad, said in (("env.id=toy_env:ToyRaech-v0", "env.id='toy_env:ToyRaech-v0' is not a registered gymnasium "
                                                      "environment (module 'toy_env' registers none of that name) "
                                                      "(did you mean 'ToyReach-v0'?)"),
                      ("env.id=no_such_module:ToyReach-v0", "env.id='no_such_module:ToyReach-v0': module "
                                                            "'no_such_module' cannot be imported "
                                                            "(ModuleNotFoundError")):
        proc = cli(TINY + args + [bad], tmp_path, env=env, check=False)
        lines = [line for line in proc.stderr.splitlines() if line.strip()]
        assert proc.returncode == 2 and len(lines) == 1 and said in lines[0], proc.stderr
    assert not (tmp_path / "results").exists()
