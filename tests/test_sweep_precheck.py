"""The pre-check sees every job of a sweep: the jobs are Hydra's own (its BasicSweeper's
product of the preset's and the command line's sweeps), and a job checked by laying swept
values on a composed config is the job Hydra composes."""
import pytest
from hydra import compose, initialize_config_dir
from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import OmegaConf

from discor_platform.__main__ import config_dir
from discor_platform.config.errors import ConfigError
from discor_platform.config.precheck import _Jobs, precheck, sweep_lists
from discor_platform.config.schema import register
from discor_platform.rundir import register_resolver


@pytest.fixture(autouse=True)
def _registered():
    register()
    register_resolver()


@pytest.fixture
def tree():
    with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
        yield


def test_the_jobs_are_hydra_basic_sweepers_jobs():
    preset = ["algo=sac,per_sac,discor_sac", "seed=0,1,2", "env=pendulum"]
    command = ["seed=5,6", "algo.batch_size=32,64", "env.reward_noise_std=0.5", "algo=sac,discor_sac"]
    parsed = OverridesParser.create().parse_overrides(preset + command)
    hydra_jobs = BasicSweeper.split_arguments(parsed, None)[0]
    lists = sweep_lists(parsed)
    import itertools

    assert [list(job) for job in itertools.product(*lists.values())] == hydra_jobs
    assert len(hydra_jobs) == 2 * 2 * 2


def test_a_job_with_values_laid_on_is_the_job_hydra_composes(tree):
    command = ["env=pendulum", "algo=sac,discor_sac", "algo.batch_size=32,64", "algo.hidden_sizes=[8],[16,16]",
               "seed=0,3", "env.reward_noise_std=0.5", "trainer.total_steps=${trainer.eval_every}"]
    jobs = _Jobs(sweep_lists(OverridesParser.create().parse_overrides(command)), [])
    assert len(jobs) == 16 and jobs.swept == {"algo.batch_size", "algo.hidden_sizes", "seed"}
    seen = 0
    for job, cfg in jobs:
        composed = compose("config", overrides=job)
        assert OmegaConf.to_container(cfg, resolve=True) == OmegaConf.to_container(composed, resolve=True), job
        assert OmegaConf.get_type(cfg.algo) is OmegaConf.get_type(composed.algo)
        seen += 1
    assert seen == 16 and len(jobs._composed) == 2  # one composition per algo
    # the pre-check's first job, composed with Hydra's node for its mode, serves as its base
    seeded = _Jobs(jobs.lists, [])
    first = [values[0] for values in jobs.lists.values()]
    seeded.seed(first, compose("config", overrides=first, return_hydra_config=True))
    for job, cfg in seeded:
        composed = compose("config", overrides=job)
        assert OmegaConf.to_container(cfg, resolve=True) == OmegaConf.to_container(composed, resolve=True), job


def test_a_presets_own_sweep_is_checked_job_by_job():
    # quickstart (Pendulum) sweeps its hydra.sweeper.params; the second algorithm cannot act there
    with pytest.raises(ConfigError, match="algo=dqn needs a discrete action space but env=pendulum is continuous"):
        precheck(["experiment=quickstart", "hydra.sweeper.params.algo='sac,dqn'"], config_dir())
    precheck(["experiment=quickstart", "hydra.sweeper.params.algo='sac,dqn'", "hydra.mode=RUN"],
             config_dir())  # one run
    precheck(["experiment=quickstart", "hydra.sweeper.params.algo='sac,dqn'", "algo=sac"],
             config_dir())  # the command wins


def test_a_sweep_over_presets_reads_no_presets_sweep_as_hydra_does():
    # Hydra's sweeper is set up from the config composed without swept overrides: no preset, no params
    assert precheck(["experiment=quickstart,tabular_sampled"], config_dir(), multirun=True) == 2


def test_group_globs_expand_as_hydra_expands_them():
    assert precheck(["env=glob(grid16*)", "algo=fqi", "trainer=exact"], config_dir(), multirun=True) == 5
    assert precheck(["experiment=quickstart", "+hydra.sweeper.params.env='glob(grid16o*)'",
                     "hydra.sweeper.params.algo=dqn"], config_dir()) == 3  # the preset's seeds 0,1,2


def test_a_later_override_of_a_swept_key_wins_as_in_hydra(tree):
    for command in (["env=pendulum", "seed=1,2", "++seed=5"],
                    ["env=pendulum", "algo=discor_sac", "algo.weighting.tau_init=1,2",
                     "algo.weighting={name:discor,tau_init:3}"]):
        jobs = _Jobs(sweep_lists(OverridesParser.create().parse_overrides(command)), [])
        assert not jobs.swept
        for job, cfg in jobs:
            assert OmegaConf.to_container(cfg, resolve=True) == \
                OmegaConf.to_container(compose("config", overrides=job), resolve=True), job
