"""A run directory whose files have become the wrong kind of thing, or are damaged: the re-run
refuses in one line naming the path, before it touches anything (a checkpoints/ that had
become a file used to cut eval.csv and train.csv back to their headers, then fail)."""
import shutil
from pathlib import Path

import pytest

from conftest import TINY, cli

ARGS = TINY + ["env=pendulum", "algo=sac", "trainer.total_steps=150"]


def _as_file(path: Path) -> None:
    shutil.rmtree(path) if path.is_dir() else path.unlink()
    path.write_text("not a folder\n")


def _as_folder(path: Path) -> None:
    path.unlink()
    path.mkdir()


def _torn(path: Path) -> None:
    path.write_bytes(path.read_bytes()[: len(path.read_bytes()) // 2])


DAMAGE = {
    "checkpoints a file": (lambda d: _as_file(d / "checkpoints"), "checkpoints is a file where the run keeps a folder"),
    ".hydra a file": (lambda d: _as_file(d / ".hydra"), ".hydra is a file where the run keeps a folder"),
    "eval.csv a folder": (lambda d: _as_folder(d / "eval.csv"), "eval.csv is a folder where the run keeps a file"),
    "run.json a folder": (lambda d: _as_folder(d / "run.json"), "run.json is a folder where the run keeps a file"),
    "run.json torn": (lambda d: _torn(d / "run.json"), "run.json is not JSON"),
    "run.json empty": (lambda d: (d / "run.json").write_text(""), "run.json is not JSON"),
    "run.json a list": (lambda d: (d / "run.json").write_text("[1, 2]"), "run.json holds a list"),
    "config garbage": (lambda d: (d / ".hydra" / "config.yaml").write_text("a: [\n"), ".hydra/config.yaml is not YAML"),
    "config a list": (lambda d: (d / ".hydra" / "config.yaml").write_text("[1, 2]\n"),
                      ".hydra/config.yaml holds a list"),
    "checkpoint misnamed": (lambda d: (d / "checkpoints" / "step_abc").mkdir(),
                            "checkpoints/step_abc is not a checkpoint folder"),
    "checkpoint a file": (lambda d: _as_file(next((d / "checkpoints").glob("step_*"))),
                          "is a file where a checkpoint folder belongs"),
    "log header not utf-8": (lambda d: (d / "train.csv").write_bytes(b"st\xffep\r\n"),
                             "train.csv's header line has a byte that is not UTF-8"),
}


def test_what_others_leave_beside_the_checkpoints_and_a_start_killed_before_run_json_are_no_damage(finished, tmp_path):
    cwd = tmp_path / "cwd"
    shutil.copytree(finished, cwd)
    (run_dir,) = [p.parent for p in (cwd / "results" / "runs").rglob(".hydra")]
    (run_dir / "checkpoints" / ".DS_Store").write_text("")  # a file manager's, not ours
    assert "already finished" in cli(ARGS, cwd).stdout
    (run_dir / "run.json").unlink()  # a first start killed before run.json, mid-way through .hydra/
    (run_dir / ".hydra" / "config.yaml").write_text("")
    for name in ("eval.csv", "train.csv"):
        (run_dir / name).unlink()
    shutil.rmtree(run_dir / "checkpoints")
    assert "finished" in cli(ARGS, cwd).stdout  # starts over, .hydra/ written again


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    cwd = tmp_path_factory.mktemp("finished")
    cli(ARGS, cwd)
    return cwd


def _snapshot(root: Path) -> dict:
    return {str(p.relative_to(root)): (p.read_bytes() if p.is_file() else None) for p in sorted(root.rglob("*"))}


@pytest.mark.parametrize("case", list(DAMAGE))
def test_a_damaged_run_directory_is_refused_in_one_line_and_left_as_it_was(finished, tmp_path, case):
    damage, message = DAMAGE[case]
    cwd = tmp_path / "cwd"
    shutil.copytree(finished, cwd)
    (run_dir,) = [p.parent for p in (cwd / "results" / "runs").rglob(".hydra")]
    damage(run_dir)
    before = _snapshot(run_dir)
    out = cli(ARGS, cwd, check=False)
    assert out.returncode != 0
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and message in lines[0] and "is damaged" in lines[0], out.stderr
    assert "Traceback" not in out.stderr
    after = _snapshot(run_dir)
    after.pop(".lock", None)
    before.pop(".lock", None)
    assert after == before  # nothing truncated, nothing written


def test_the_mc_layout_rule_holds_only_where_the_monte_carlo_check_exists(tmp_path):
    """trainer.mc_value_error shapes eval.csv for online single-task runs; tabular and multi-task
    runs have no mc_* columns, so changing it there changes nothing and may resume."""
    import pytest
    from omegaconf import OmegaConf

    from discor_platform import rundir
    from discor_platform.config.errors import ConfigError
    from discor_platform.lifecycle import log_layout_keys

    (tmp_path / ".hydra").mkdir()
    for env, refused in (({"suite": "classic", "name": "pendulum"}, True),
                         ({"suite": "tabular", "name": "cliffwalk"}, False),
                         ({"suite": "metaworld_mt", "name": "mt10", "id": "Meta-World/MT10"}, False)):
        saved = {"trainer": {"source": "online", "mc_value_error": True}, "env": env}
        (tmp_path / ".hydra" / "config.yaml").write_text(OmegaConf.to_yaml(saved))
        now = OmegaConf.create({"trainer": {"source": "online", "mc_value_error": False}, "env": env})
        if refused:
            with pytest.raises(ConfigError,
                               match="trainer.mc_value_error=true, which decides the columns of its eval.csv"):
                rundir.check_log_layout(tmp_path, now, log_layout_keys(now))
        else:
            rundir.check_log_layout(tmp_path, now, log_layout_keys(now))
