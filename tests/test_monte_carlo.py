"""The Monte-Carlo check compares the critics with the quantity they estimate: SAC's soft
return of its stochastic policy, DQN's greedy return, the reward training sees (clipped on
Atari), episodes continued past the time limit; and it leaves training's random stream alone."""
import math

import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from discor_platform.__main__ import config_dir
from discor_platform.config.schema import register
from discor_platform.config.schema import DQNConfig, SACConfig
from discor_platform.envs import EnvSpec, make_env, make_mc_env, spec_of, time_limit


def _env_cfg(name: str, *overrides):
    register()
    with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
        return compose("config", overrides=[f"env={name}", *overrides]).env


def _sac(obs_dim=3, act_dim=1):
    torch.manual_seed(0)
    spec = EnvSpec((obs_dim,), "continuous", act_dim, None, None, ["t"], False, 200)
    return __import__("discor_platform.agents.sac", fromlist=["SAC"]).SAC(
        OmegaConf.structured(SACConfig(hidden_sizes=[16, 16], init_alpha=0.3)), spec, torch.device("cpu"))


def test_sac_mc_policy_samples_pi_and_gives_minus_alpha_log_pi_by_hand():
    agent = _sac()
    obs = np.random.default_rng(0).normal(size=(64, 3)).astype(np.float32)
    torch.manual_seed(1)
    action, bonus = agent.mc_policy(obs)
    # the same draw again, by hand: u ~ N(mean, std), a = tanh(u), log pi by the change of variables
    torch.manual_seed(1)
    with torch.no_grad():
        mean, log_std = agent.actor(torch.as_tensor(obs))
    u = mean + log_std.exp() * torch.randn_like(mean)
    normal = torch.distributions.Normal(mean.double(), log_std.exp().double())
    log_pi = (normal.log_prob(u.double()) - torch.log(1 - torch.tanh(u.double()) ** 2)).sum(-1)
    np.testing.assert_allclose(action, torch.tanh(u).numpy(), rtol=1e-6)
    np.testing.assert_allclose(bonus, (-0.3 * log_pi).numpy(), rtol=1e-4, atol=1e-5)


def test_dqn_mc_policy_is_greedy_without_a_bonus_and_boltzmann_with_the_soft_one():
    from discor_platform.agents.dqn import DQN

    spec = EnvSpec((4,), "discrete", 3, None, None, ["t"], False, 10)
    obs = np.random.default_rng(0).normal(size=(200, 4)).astype(np.float32)
    greedy = DQN(OmegaConf.structured(DQNConfig(hidden_sizes=[16])), spec, torch.device("cpu"))
    action, bonus = greedy.mc_policy(obs)
    q = greedy.q(torch.as_tensor(obs)).detach().numpy()
    assert (action == q.argmax(-1)).all() and (bonus == 0).all()
    soft = DQN(OmegaConf.structured(DQNConfig(hidden_sizes=[16], alpha=0.5)), spec, torch.device("cpu"))
    action, bonus = soft.mc_policy(obs)
    q = soft.q(torch.as_tensor(obs)).detach().double().numpy()
    log_pi = q / 0.5 - np.log(np.exp(q / 0.5).sum(-1, keepdims=True))
    np.testing.assert_allclose(bonus, -0.5 * log_pi[np.arange(200), action], rtol=1e-9)


def test_the_mc_env_runs_past_the_time_limit_on_the_reward_training_clips():
    cfg = OmegaConf.create({**OmegaConf.to_container(_env_cfg("pendulum")), "clip_reward": True})  # as Atari's
    env = make_mc_env(cfg, seed=0, horizon=300)
    env.reset(seed=0)
    rewards, truncated, steps = [], False, 0
    while not truncated:
        _, r, _, truncated, _ = env.step(np.zeros(1, np.float32))
        rewards.append(r)
        steps += 1
    assert steps == 300  # Pendulum's own limit is 200
    assert min(rewards) >= -1.0 and min(rewards) < -0.5  # Pendulum's reward (down to -16) clipped
    plain = _env_cfg("pendulum")
    assert time_limit(plain, spec_of(plain, make_env(plain, 0, train=False))) == 200


def test_atari_has_a_time_limit_for_the_check():
    pytest.importorskip("ale_py", reason="the atari extra is not installed")
    from discor_platform.envs import atari

    cfg = _env_cfg("pong")
    spec = EnvSpec((4, 84, 84), "discrete", 6, None, None, ["pong"], False, 0)
    assert time_limit(cfg, spec) == atari.TIME_LIMIT == 27_000
    # a limit the user sets is the one the check keeps (the game truncates there too)
    assert time_limit(_env_cfg("pong", "env.max_episode_steps=500"), spec) == 500


def test_metaworld_episodes_may_run_past_its_own_horizon():
    pytest.importorskip("metaworld", reason="the metaworld extra is not installed")
    cfg = _env_cfg("mt1", "env.task=reach-v3")
    env = make_mc_env(cfg, seed=0, horizon=520)  # Meta-World raises past 500 steps by itself
    env.reset(seed=0)
    truncated, steps = False, 0
    while not truncated:
        _, _, _, truncated, _ = env.step(np.zeros(4, np.float32))
        steps += 1
    assert steps == 520


def test_the_check_is_reproducible_and_leaves_trainings_random_stream_alone():
    from discor_platform.evaluation.monte_carlo import MonteCarloCheck

    cfg = _env_cfg("pendulum")
    agent = _sac()

    def probe(o, a):
        return agent.critic_values(torch.as_tensor(o, dtype=torch.float32), torch.as_tensor(a)).numpy(), None

    check = MonteCarloCheck(lambda h: make_mc_env(cfg, 0, h), 200, seed=0, episodes=1, probe=probe, gamma=0.99)
    torch.manual_seed(123)
    before = torch.get_rng_state()
    first = check.run(agent, step=1000)
    assert torch.equal(torch.get_rng_state(), before)
    assert first == check.run(agent, step=1000) != check.run(agent, step=2000)  # draws seeded by the step
    assert check.horizon == 200 + math.ceil(math.log(1e-3) / math.log(0.99))
    check.close()
