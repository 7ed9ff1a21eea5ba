"""Each schema checks the ranges of its own keys (``check``): called on its node alone, outside
config/validate.py, it refuses one bad value in one line and accepts the composed defaults."""
import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from discor_platform.__main__ import config_dir
from discor_platform.config.errors import ConfigError
from discor_platform.config.schema import (DQNConfig, EnvConfig, FQIConfig, LoggerConfig, RunConfig, SACConfig,
                                           TrainerConfig, register)

register()

SAC, DQN, FQI = ["algo=sac"], ["env=cartpole", "algo=dqn"], ["env=cliffwalk", "algo=fqi", "trainer=exact"]
# (the run's overrides, the node the schema owns, its schema, the bad override, the message)
CASES = [
    (SAC, "algo", SACConfig, "algo.actor_lr=0", "algo.actor_lr must be > 0, got 0"),
    (SAC, "algo", SACConfig, "algo.init_alpha=-1", "algo.init_alpha must be > 0, got -1"),
    (SAC, "algo", SACConfig, "algo.target_update_rate=1.5", "algo.target_update_rate must be in (0, 1], got 1.5"),
    (SAC, "algo", SACConfig, "algo.gamma=1.0", "algo.gamma must be in [0, 1), got 1.0"),
    (SAC, "algo", SACConfig, "algo.batch_size=0", "algo.batch_size must be >= 1, got 0"),
    (DQN, "algo", DQNConfig, "algo.lr=0", "algo.lr must be > 0, got 0"),
    (DQN, "algo", DQNConfig, "algo.target_update_period=0", "algo.target_update_period must be > 0, got 0"),
    (DQN, "algo", DQNConfig, "algo.hidden_sizes=[0]", "algo.hidden_sizes must be a non-empty list of positive"),
    (DQN, "algo", DQNConfig, "algo.eps_end=2", "algo.eps_end must be in [0, 1], got 2"),
    (FQI, "algo", FQIConfig, "algo.lr=-1", "algo.lr must be > 0, got -1"),
    (FQI, "algo", FQIConfig, "algo.gamma=-0.5", "algo.gamma must be in [0, 1), got -0.5"),
    (SAC, "trainer", TrainerConfig, "trainer.log_every=0", "trainer.log_every must be >= 1, got 0"),
    (SAC, "trainer", TrainerConfig, "trainer.warmup_steps=-1", "trainer.warmup_steps must be >= 0, got -1"),
    (SAC, "env", EnvConfig, "env.num_envs=0", "env.num_envs must be >= 1, got 0"),
    (SAC, "env", EnvConfig, "env.reward_noise_std=-1", "env.reward_noise_std must be >= 0, got -1"),
    (DQN, "env", EnvConfig, "env.max_episode_steps=0", "env.max_episode_steps must be >= 1 or null, got 0"),
    (SAC, "logger", LoggerConfig, "logger.wandb_project=a/b", "logger.wandb_project must be 1 to 128 characters"),
    (SAC, "", RunConfig, "threads=2000", "threads must be in [0, 1024]"),
    (SAC, "", RunConfig, "seed=-3", "seed must be >= 0"),
]


def _node(overrides, path):
    with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
        cfg = compose("config", overrides=overrides)
    return OmegaConf.select(cfg, path) if path else cfg


@pytest.mark.parametrize("run,path,schema,bad,message", CASES, ids=[c[3] for c in CASES])
def test_a_schema_refuses_a_bad_value_of_its_own_keys(run, path, schema, bad, message):
    extra = ["logger.wandb=true"] if path == "logger" else []
    good = _node(run + extra, path)
    assert OmegaConf.get_type(good) is schema or path in ("env", "")  # env: a suite's subclass; the root: a dict
    schema.check(good)  # the composed defaults pass
    with pytest.raises(ConfigError) as err:
        schema.check(_node(run + extra + [bad], path))
    assert message in str(err.value) and "\n" not in str(err.value)
