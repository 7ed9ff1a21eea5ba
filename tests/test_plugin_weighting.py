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
    keys = ("strength",)  # its yaml's own keys: any other is refused, as a schema's are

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
    typo = cli(TINY + args + ["+algo.weighting.strenght=3"], tmp_path, env=env, check=False)
    assert typo.returncode == 2 and "Traceback" not in typo.stderr
    assert "unknown key 'algo.weighting.strenght' (did you mean 'strength'?)" in typo.stderr, typo.stderr
    assert not (tmp_path / "results").exists()  # refused before anything was written


# ---- exact mode: a distribution over every (s, a), from outside the package ----------------
EXACT_TOY = '''
import torch

from discor_platform.weighting.exact import ExactWeighting


class FirstHalf(ExactWeighting):
    """Twice the weight on the first half of the (s, a) rows."""

    def distribution(self, target):
        w = torch.ones(target.numel(), device=self.device)
        w[: target.numel() // 2] = 2.0
        return w / w.sum()
'''

EXACT_YAML = """_target_: toy_exact.FirstHalf
name: first_half
"""

EXACT = ["env=cliffwalk", "algo=fqi", "trainer=exact", "trainer.total_steps=3", "trainer.eval_every=3",
         "trainer.progress_bar=false", "threads=1"]


def test_an_exact_mode_weighting_from_one_file_and_one_yaml_trains_through_the_cli(tmp_path):
    args, env = plugin(tmp_path, "toy_exact", EXACT_TOY, "algo/weighting", "first_half", EXACT_YAML)
    work = tmp_path / "work"
    work.mkdir()
    cli(EXACT + args, work, env=env)
    (run,) = run_dirs(work)
    train = pd.read_csv(run / "train.csv")
    # ESS of weights 2:1 over two halves, (sum w)^2 / (N sum w^2) = 9 / (2 * 5) = 0.9, computed from the toy's
    assert abs(train["weight_ess"].iloc[-1] - 0.9) < 1e-3, train["weight_ess"].tolist()
    assert (run / "eval.csv").exists()


def test_a_plugin_runs_only_in_the_mode_its_class_is_for(tmp_path):
    online, env = _plugin(tmp_path)  # an online (sampled-mode) distribution, asked for exact mode
    proc = cli(EXACT + online, tmp_path, env=env, check=False)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert proc.stderr.strip().splitlines()[-1].endswith("algo/weighting=reward_weighted is sampled mode only; "
                                                         "exact mode's Unif(s, a) is algo/weighting=uniform")
    stranger = cli(EXACT + online + ["algo.weighting._target_=collections.OrderedDict"], tmp_path, env=env,
                   check=False)
    assert stranger.returncode == 2 and "Traceback" not in stranger.stderr
    assert "algo.weighting._target_='collections.OrderedDict' is not a training distribution" in stranger.stderr
    assert not (tmp_path / "results").exists()


OLD_OBSERVE = TOY + '''

class NoCarry(RewardWeighted):
    """observe as it was before DisCor's proposal became a value: no carry."""

    def observe(self, idx, batch, info, agent):
        return {}
'''


def test_a_plugin_method_the_loop_cannot_call_is_refused_before_any_compute(tmp_path):
    args, env = plugin(tmp_path, "toy_weighting", OLD_OBSERVE, "algo/weighting", "reward_weighted", YAML)
    proc = cli(TINY + args + ["algo.weighting._target_=toy_weighting.NoCarry"], tmp_path, env=env, check=False)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert proc.stderr.strip().splitlines()[-1].endswith(
        "algo.weighting._target_='toy_weighting.NoCarry': NoCarry has observe(idx, batch, info, agent), which "
        "cannot take the loop's call observe(idx, batch, info, agent, carry) (docs/extending.md)"), proc.stderr
    assert not (tmp_path / "results").exists()
