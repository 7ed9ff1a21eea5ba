"""A training distribution added from outside the package: one Python file and one yaml under
algo/weighting/ whose ``_target_`` names the class (Hydra's convention), found through
hydra.searchpath and trained through the CLI; its ClassVars are what validation reads."""
import pandas as pd
import yaml

from conftest import cli, plugin, run_dirs

TOY = '''
import torch

from discor_platform.config.errors import require
from discor_platform.weighting.uniform import Uniform


class RewardWeighted(Uniform):
    """w proportional to 1 + strength |r| over the batch (sampling stays uniform)."""
    equal_weights = False
    fusable = False

    @classmethod
    def check(cls, w, source):  # its own keys' ranges, read by validation like a schema's
        require(w.strength >= 0, f"algo.weighting.strength must be >= 0, got {w.strength}")

    def __init__(self, cfg, **parts):
        self.strength = float(cfg.strength)

    def weights(self, idx, batch, agent):
        w = 1.0 + self.strength * batch["reward"].abs().reshape(-1)
        return w / w.sum()
'''

YAML = """# the toy distribution of tests/test_plugin_weighting.py
_target_: toy_weighting.RewardWeighted
name: reward_weighted
strength: 2.0
"""

TINY = ["env=pendulum", "algo=sac", "trainer.total_steps=300", "trainer.warmup_steps=100", "trainer.log_every=100",
        "trainer.eval_every=300", "trainer.eval_episodes=1", "algo.hidden_sizes=[16,16]", "algo.batch_size=32",
        "trainer.progress_bar=false", "threads=1"]


def _plugin(tmp_path):
    return plugin(tmp_path, "toy_weighting", TOY, "algo/weighting", "reward_weighted", YAML)


def test_a_weighting_from_one_file_and_one_yaml_trains_through_the_cli(tmp_path):
    args, env = _plugin(tmp_path)
    work = tmp_path / "work"
    work.mkdir()
    cli(TINY + args, work, env=env)
    (run,) = run_dirs(work)
    saved = yaml.safe_load((run / ".hydra" / "config.yaml").read_text())
    assert saved["algo"]["weighting"] == {"_target_": "toy_weighting.RewardWeighted", "name": "reward_weighted",
                                          "strength": 2.0}
    train = pd.read_csv(run / "train.csv")
    assert train["updates"].iloc[-1] == 201  # updates from the warm-up's last step on
    # the weights' statistics are computed from the toy's weights, not taken as uniform ones
    assert (train["weight_ess"] < 1.0).all() and (train["weight_max"] > 1.0).all()
    assert (run / "eval.csv").exists()


def test_the_plugin_class_says_what_it_supports(tmp_path):
    args, env = _plugin(tmp_path)
    proc = cli(TINY + args + ["seeds=2"], tmp_path, env=env, check=False)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "seeds= supports the weightings" in proc.stderr and "algo.weighting=reward_weighted" in proc.stderr
    bad = cli(TINY + args + ["algo.weighting._target_=toy_weighting.Missing"], tmp_path, env=env, check=False)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert "algo.weighting._target_='toy_weighting.Missing' cannot be imported" in bad.stderr
    neg = cli(TINY + args + ["algo.weighting.strength=-1"], tmp_path, env=env, check=False)
    assert neg.returncode == 2 and "Traceback" not in neg.stderr
    assert neg.stderr.strip().splitlines()[-1].endswith("algo.weighting.strength must be >= 0, got -1")
    assert not (tmp_path / "results").exists()  # refused before anything was written
