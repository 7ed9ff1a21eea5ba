"""A new built-in training distribution is one Python file in discor_platform/weighting/ and one
yaml in conf/algo/weighting/ naming it by ``_target_``: the same path a plug-in takes, with no
registry, schema or list to edit. The test adds one to a copy of the package (shipped layout:
conf/ inside it) and trains it through that copy's CLI."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd

from conftest import cli, run_dirs
from test_plugin_weighting import TINY, TOY

ROOT = Path(__file__).resolve().parents[1]
YAML = """# algo/weighting=reward_weighted: w proportional to 1 + strength |r| (sampling stays uniform)
_target_: discor_platform.weighting.reward_weighted.RewardWeighted
name: reward_weighted
strength: 2.0
"""


def _package_with_one_more_weighting(tmp_path: Path) -> Path:
    src = tmp_path / "src"
    shutil.copytree(ROOT / "discor_platform", src / "discor_platform", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "conf", src / "discor_platform" / "conf")  # where a wheel ships it
    (src / "discor_platform" / "weighting" / "reward_weighted.py").write_text(TOY)   # the one file
    (src / "discor_platform" / "conf" / "algo" / "weighting" / "reward_weighted.yaml").write_text(YAML)  # one yaml
    return src


def test_a_new_builtin_weighting_is_one_file_and_one_yaml(tmp_path):
    src = _package_with_one_more_weighting(tmp_path)
    work = tmp_path / "work"
    work.mkdir()
    # PYTHONPATH comes before the installed package (an editable install's finder is asked last)
    env = {"PYTHONPATH": os.pathsep.join([str(src), os.environ.get("PYTHONPATH", "")])}
    which = "import discor_platform; print(discor_platform.__file__)"
    where = subprocess.run([sys.executable, "-c", which], cwd=work, env=dict(os.environ, **env),
                           capture_output=True, text=True, check=True)
    assert Path(where.stdout.strip()).parent == src / "discor_platform"  # the copy, not the installed package
    listed = cli(["--help"], work, env=env)
    (line,) = [ln for ln in listed.stdout.splitlines() if ln.strip().startswith("algo/weighting:")]
    assert "reward_weighted" in line and "discor" in line  # an option of the package's own group
    cli(TINY + ["algo/weighting=reward_weighted"], work, env=env)
    (run,) = run_dirs(work)
    train = pd.read_csv(run / "train.csv")
    assert (train["weight_ess"] < 1.0).all() and (train["weight_max"] > 1.0).all()  # its weights, not uniform
    typo = cli(TINY + ["algo/weighting=reward_weighted", "+algo.weighting.strenght=3"], work, env=env, check=False)
    assert typo.returncode == 2 and "did you mean 'strength'?" in typo.stderr, typo.stderr
    # and the installed package, which lacks it, lists it nowhere
    assert "reward_weighted" not in cli(["--help"], work).stdout
