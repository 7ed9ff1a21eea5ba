"""Every option of every group composes and validates; each kind of bad input fails before
any compute with a one-line error, a non-zero exit and no traceback."""
import json
import os
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

from conftest import TINY, cli, run_dirs
from discor_platform.__main__ import config_dir
from discor_platform.config.groups import group_options, is_user_group, user_groups
from discor_platform.config.schema import register
from discor_platform.config.validate import EXACT_ONLY_WEIGHTINGS, SAMPLED_ONLY_WEIGHTINGS, validate
from discor_platform.tabular import MDP_NAMES

register()


def _all_options():
    with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
        return [(g, o) for g in user_groups() for o in group_options(g)]


@pytest.mark.parametrize("group,option", _all_options())
def test_every_option_composes_and_validates(group, option):
    # debug and variant are appended to the defaults list (+debug=smoke), not chosen
    overrides = [f"{'+' if group in ('debug', 'variant') else ''}{group}={option}"]
    exact = ["env=grid16randomobs", "algo=fqi", "trainer=exact"]
    if ((group, option) in (("algo", "fqi"), ("trainer", "exact"))
            or option in EXACT_ONLY_WEIGHTINGS + ("onpolicy", "discor_oracle")):
        overrides = exact + overrides  # exact-mode parts need the other two and a tabular env
    elif option in SAMPLED_ONLY_WEIGHTINGS:
        overrides += ["env=grid16randomobs", "algo=dqn"]
    elif group == "mode":  # mode=exact chooses algo and trainer itself: it needs only a tabular env
        overrides += ["env=grid16randomobs"]
    elif group == "env" and option in MDP_NAMES:
        overrides += ["algo=dqn"]
    with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
        cfg = compose("config", overrides=overrides)
        # pair each option with a compatible partner: DQN needs discrete actions
        if cfg.algo.name == "dqn" and cfg.env.action_type != "discrete":
            cfg = compose("config", overrides=overrides + ["env=cartpole"])
        elif cfg.env.action_type == "discrete" and cfg.algo.name not in ("dqn", "fqi"):
            cfg = compose("config", overrides=overrides + ["algo=dqn"])
    if cfg.env.suite == "atari":
        pytest.importorskip("ale_py", reason="the atari extra is not installed")
    if cfg.env.suite in ("metaworld", "metaworld_mt"):
        pytest.importorskip("metaworld", reason="the metaworld extra is not installed")
    if cfg.env.suite == "mujoco":
        pytest.importorskip("mujoco", reason="the mujoco extra is not installed")
    validate(cfg)


def test_groups_required_by_the_brief_exist():
    with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
        groups = set(user_groups())
        assert {"algo", "algo/weighting", "env", "logger", "experiment", "trainer"} <= groups
        assert {"stick_pull", "push_wall", "stick_push", "dial_turn", "hammer", "peg_insert_side", "mt1",
                "pendulum", "halfcheetah", "hopper", "walker2d", "ant"} <= set(group_options("env"))


def test_the_one_lookup_group_check_agrees_with_the_listing():
    with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
        groups = user_groups()
        assert all(is_user_group(g) for g in groups)
        not_groups = ["seed", "algo.batch_size", "hydra/launcher", "hydra", "protocol", "protocol/tabular", "nope",
                      "algo/nope", "trainer.total_steps"]
        assert not any(is_user_group(k) for k in not_groups)


BAD = [
    (["algo=sacc"], "unknown algo 'sacc' (did you mean 'sac'?); valid choices: discor_dqn, discor_sac, dqn,"),
    (["algo=dqn"], "algo=dqn needs a discrete action space but env=pendulum is continuous; "
                   "algorithms for continuous actions: sac"),
    (["algo=discor_sac", "algo.weighting.output=exp"], "valid choices: linear, softplus, relu"),
    (["algo=discor_sac", "algo.weighting.next_actions=both"], "valid choices: shared, independent"),
    (["algo=per_sac", "algo.weighting.critic_reduce=min"], "valid choices: mean, max"),
    (["algo/weighting=per", "algo.weighting.beta0=2"], "algo.weighting.beta0 must be in [0, 1]"),
    (["env=pendulm"], "valid choices: ant, asterix, atari, breakout, cartpole"),
    (["env=atari", "algo=dqn", "env.game=pongg"], "env.game='pongg' is not an ALE game (did you mean 'pong'?)"),
    (["experiment=atari", "debug=smoke"],
     "debug is appended to the defaults, write +debug=smoke (valid choices: smoke)"),
    (["env=mt10", "env.num_envs=3"], "env.num_envs=3: MT10 steps one env per task, so it must be 10"),
    (["algo/weighting=pre"], "unknown algo/weighting 'pre'"),
    (["+typo=1"], "unknown key 'typo'"),
    (["+algo.batch_sise=3"], "unknown key 'algo.batch_sise' (did you mean 'batch_size'?)"),
    (["algo.tau=0.01"], "'algo.tau' is now 'algo.target_update_rate'"),  # tau is DisCor's temperature alone
    (["trainer.totl_steps=5"], "trainer.totl_steps"),
    (["trainer.total_steps=abc"], "bad value for 'trainer.total_steps'"),
    (["trainer.total_steps=0"], "trainer.total_steps must be >= 1"),
    (["algo.gamma=1.5"], "algo.gamma must be in [0, 1)"),
    (["algo.hidden_sizes=[]"], "algo.hidden_sizes must be a non-empty list"),
    (["device=tpu"], "valid choices: cpu, cuda, auto"),
    (["env=cartpole"], "algo=sac needs a continuous action space but env=cartpole is discrete; "
                       "algorithms for discrete actions: dqn"),
    (["env=mt1", "env.task=hamer-v3"], "is not a MetaWorld v3 task (did you mean 'hammer-v3'?)"),
    (["-m", "seed=0,1", "algo=sac,sacc"], "unknown algo 'sacc'"),
    (["env=cartpole", "algo=dqn", "algo.optimizer=rmsprop_tf"], "valid choices: rmsprop, rmsprop_torch, adam"),
    (["env=cartpole", "algo=discor_dqn", "algo.error_next_action=behaviour"], "valid choices: online, target"),
    (["env=cliffwalk", "algo=fqi", "trainer=exact", "algo/weighting=discor", "algo.weighting.exact_base=buffer"],
     "valid choices: uniform, replay"),
    (["env=cliffwalk", "algo=discor_dqn", "algo.weighting.exact_base=replay"], "exact_base is exact mode only"),
    (["env=cliffwalk", "algo=fqi", "trainer=exact", "algo/weighting=discor", "algo.weighting.delta_init=one"],
     "valid choices: zero, true_error, reward_bound"),
    (["env=cliffwalk", "algo=discor_dqn", "algo.weighting.delta_init=true_error"],
     "delta_init=true_error is exact mode only"),
    (["env=cliffwalk", "algo=discor_dqn", "algo.weighting.delta_init=reward_bound"],
     "delta_init=reward_bound is exact mode only"),
    (["seed=-1"], "seed must be >= 0"),
    (["seeds=[-1,2]"], "every seed must be >= 0"),
    (["logger=wandb", "logger.wandb_mode=bogus"], "valid choices: offline, online, disabled"),
    (["-m", "trainer.total_steps=100,-1"], "trainer.total_steps must be >= 1"),
    (["-m", "seed=0,1", "seeds=[3,4]"], "seed is swept (0,1) while seeds= lists the seeds each job trains"),
    (["experiment=gym", "seeds=[402,4688],[7215,5148]"], "fix seed to one value (e.g. seed=402)"),
]


@pytest.mark.parametrize("args,message", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_input_is_one_line_error_before_any_compute(workdir, args, message):
    if any("mt1" in a for a in args):
        pytest.importorskip("metaworld", reason="the metaworld extra is not installed")
    proc = cli(args, workdir, check=False)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("discor_platform: error: ")
    assert message in lines[0]
    assert not Path(workdir, "results").exists()  # nothing was written


def test_help_lists_every_group_and_option(workdir):
    out = cli(["--help"], workdir).stdout
    for group in ("algo", "algo/weighting", "env", "experiment", "logger", "trainer"):
        assert f"  {group}: " in out
    assert "hammer" in out and "quickstart" in out and "_schema" not in out


def test_run_dir_is_a_function_of_the_configuration(workdir):
    from discor_platform.rundir import run_dir_name

    ch = {"experiment": None, "env": "pendulum", "algo": "sac"}
    base = run_dir_name(ch, ["seed=3", "env=pendulum"], 3)
    assert base.endswith(os.path.join("results", "runs", "default", "pendulum", "sac", "seed3"))
    a = run_dir_name(ch, ["trainer.total_steps=10", "algo.batch_size=8"], 3)
    b = run_dir_name(ch, ["algo.batch_size=8", "trainer.total_steps=10"], 3)
    assert a == b != base  # order does not matter, the overrides do
    # Settings that cannot change results do not fork the run directory.
    assert run_dir_name(ch, ["trainer.progress_bar=false", "threads=1", "logger=wandb"], 3) == base
    # the device does: device=cpu,cuda are two runs (one may still resume the other's directory)
    assert run_dir_name(ch, ["device=cuda"], 3) != run_dir_name(ch, ["device=cpu"], 3)


def test_run_dir_names_the_task_game_or_id_an_override_gives_the_env(tmp_path, monkeypatch):
    from discor_platform.rundir import env_label, run_dir_name

    monkeypatch.chdir(tmp_path)
    mt1 = {"experiment": None, "env": "mt1", "algo": "sac"}
    path = run_dir_name(mt1, ["env=mt1", "env.task=door-open-v3"], 0)
    assert path.endswith(os.path.join("runs", "default", "mt1-door-open-v3", "sac", "seed0"))  # named, not hashed
    assert run_dir_name(mt1, ["env.task=door-open-v3", "algo.batch_size=8"], 0) != path
    atari = {"experiment": None, "env": "atari", "algo": "dqn"}
    assert os.path.join("atari-space_invaders", "dqn", "seed1") in run_dir_name(atari, ["env.game='space_invaders'"], 1)
    assert env_label("pendulum", ["env.id=MountainCarContinuous-v0"]) == "pendulum-MountainCarContinuous-v0"
    assert env_label("pendulum", ["env.id=my_envs.toy:Toy-v0"]) == "pendulum-my_envs.toy_Toy-v0"  # one path part
    assert env_label("pendulum", ["seed=1"]) == "pendulum"
    # A run made when the task went into the hash keeps its directory: the same command resumes it.
    # sha1("env.task=door-open-v3")[:8] = 689dd550, the hash of the old name
    hashed = os.path.join(tmp_path, "results", "runs", "default", "mt1", "sac-689dd550", "seed0")
    os.makedirs(hashed)
    assert run_dir_name(mt1, ["env.task=door-open-v3"], 0) == hashed
    os.makedirs(path)  # unless the named one exists too
    assert run_dir_name(mt1, ["env.task=door-open-v3"], 0) == path


def test_a_run_of_an_overridden_env_id_is_named_recorded_and_reported_by_it(workdir):
    import pandas as pd
    from discor_platform.analysis.report import report

    cli(TINY + ["env=pendulum", "env.id=Pendulum-v1", "algo=sac", "trainer.mc_value_error=false"], workdir)
    (run,) = run_dirs(workdir)
    assert run.parts[-4:] == ("smoke", "pendulum-Pendulum-v1", "sac", "seed0")
    assert json.loads((run / "run.json").read_text())["env"] == "pendulum-Pendulum-v1"
    report([workdir / "results"], workdir / "report", quiet=True)
    assert set(pd.read_csv(workdir / "report" / "summary.csv")["env"]) == {"pendulum-Pendulum-v1"}


@pytest.mark.parametrize("algo,base,weighting", [("per_sac", "sac", "per"), ("discor_sac", "sac", "discor"),
                                                 ("per_dqn", "dqn", "per"), ("discor_dqn", "dqn", "discor")])
def test_named_algos_equal_base_algo_with_weighting(algo, base, weighting):
    with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
        named = compose("config", overrides=[f"algo={algo}"]).algo
        combined = compose("config", overrides=[f"algo={base}", f"algo/weighting={weighting}"]).algo
    assert named == combined and named.weighting.name == weighting


def test_a_discor_run_saved_before_next_actions_existed_resumes_as_independent(tmp_path):
    """The key is new; every run made before it drew two samples, i.e. `independent`."""
    import yaml
    from omegaconf import OmegaConf

    from discor_platform.config import history
    from discor_platform.config.errors import ConfigError

    with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
        cfg = compose("config", overrides=["algo=discor_sac"])
        shared = compose("config", overrides=["algo=discor_sac", "algo.weighting.next_actions=shared"])
    saved = yaml.safe_load(OmegaConf.to_yaml(cfg, resolve=True))
    del saved["algo"]["weighting"]["next_actions"]
    (tmp_path / ".hydra").mkdir()
    (tmp_path / ".hydra" / "config.yaml").write_text(yaml.safe_dump(saved))
    history.check_same_config(tmp_path, cfg)  # the same configuration: no error
    with pytest.raises(ConfigError, match="next_actions: 'independent' -> 'shared'"):
        history.check_same_config(tmp_path, shared)
