"""Structured config schemas: the yaml files under conf/ hold values, these hold types
(the algorithms' in algo_schema.py, the training distributions' in weighting_schema.py), each
with the ranges of its own keys (``check``; config/validate.py keeps the rules across nodes).

Each yaml names its schema in its defaults list (e.g. ``- sac_schema``); the schemas are
registered in Hydra's ConfigStore by :func:`register`. Every knob is documented here once.

The paper's symbols: gamma is ``algo.gamma``; DisCor's temperature tau is
``algo.weighting.tau_init`` (with ``tau_rate``, ``fixed_tau``) and nothing else is called tau (SAC's
Polyak rate is ``target_update_rate``); the entropy weight alpha is SAC's ``init_alpha`` /
``learn_alpha`` and, fixed, DQN's and tabular FQI's ``alpha`` (formerly ``soft_temperature``); PER's
priority exponent alpha (Schaul et al.) is ``algo.weighting.alpha``, inside PER's own node.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

from omegaconf import MISSING

from discor_platform.config.choices import Device, Precision, ReplayDevice, Source, WandbMode
from discor_platform.config.errors import require
from discor_platform.config.algo_schema import (  # noqa: F401  (re-exported: one place to import from)
    ALGO_SCHEMAS, AlgoConfig, DQNConfig, FQIConfig, OnlineAlgoConfig, SACConfig)
from discor_platform.config.weighting_schema import (  # noqa: F401  (re-exported: one place to import from)
    WEIGHTING_SCHEMAS, DisCorConfig, DisCorOracleConfig, OnPolicyConfig, PERConfig, ReplayMixtureConfig,
    UniformSAConfig, UniformWeightingConfig, WeightingConfig)

INT64 = 2 ** 63
MAX_THREADS = 1024      # torch takes a C int; far more threads than any node's cores only slow it
WANDB_NAME_MAX = 128    # wandb refuses longer project and entity names
WANDB_NAME_FORBIDDEN = "/\\#?%:"


@dataclass
class EnvConfig:
    name: str = MISSING
    # One module per suite under discor_platform/envs.
    suite: str = MISSING
    # Gymnasium id (classic, mujoco) or MetaWorld benchmark id (metaworld).
    id: str = MISSING
    # MetaWorld v3 task name (e.g. hammer-v3); unused by the other suites.
    task: Optional[str] = None
    # Declared so that incompatible algorithm choices fail before any env is built.
    action_type: str = "continuous"
    num_envs: int = 1
    # None: the environment's own limit (MetaWorld v3: 500; the paper's v1 used 150).
    max_episode_steps: Optional[int] = None
    # Paper Fig. 15: train on r + N(0, std^2), evaluate and log the clean reward.
    reward_noise_std: float = 0.0

    @classmethod
    def check(cls, e) -> None:
        require(e.num_envs >= 1, f"env.num_envs must be >= 1, got {e.num_envs}")
        require(e.reward_noise_std >= 0, f"env.reward_noise_std must be >= 0, got {e.reward_noise_std}")
        require(e.max_episode_steps is None or e.max_episode_steps >= 1,
                f"env.max_episode_steps must be >= 1 or null, got {e.max_episode_steps}")


@dataclass
class TabularEnvConfig(EnvConfig):
    """A tabular MDP of the paper's analysis (discor_platform/tabular)."""
    suite: str = "tabular"
    action_type: str = "discrete"
    # The original steps the grids without their 5% action noise (Q*, targets and d^pi use
    # it); false: the noisy dynamics everywhere. Only the grids differ.
    legacy_rollouts: bool = True
    depth: int = 5                    # the tree MDP's depth H
    # 0: the exact expected return; N > 0: the mean of N Monte-Carlo episodes instead.
    mc_eval_episodes: int = 0


@dataclass
class AtariEnvConfig(EnvConfig):
    """An Atari 2600 game through ale-py (discor_platform/envs/atari.py): the paper's and
    Dopamine's protocol by default."""
    suite: str = "atari"
    id: str = "ale"
    action_type: str = "discrete"
    game: str = "pong"                # any ALE ROM id: pong, breakout, asterix, ...
    sticky_actions: float = 0.25      # repeat-action probability (Machado et al. 2018)
    frame_skip: int = 4
    frame_stack: int = 4
    full_action_space: bool = False   # Dopamine: the game's minimal action set
    # Train on rewards clipped to [-1, 1]; evaluation and logged returns are whole-game scores.
    clip_reward: bool = True
    # None: 27,000 agent steps (108k frames).
    max_episode_steps: Optional[int] = None


@dataclass
class TrainerConfig:
    # online: step environments (every suite); exact: every (s, a) of a tabular MDP, one
    # trainer step = one FQI iteration (algo=fqi).
    source: Source = Source.online
    total_steps: int = 100_000        # environment steps, summed over env.num_envs
    warmup_steps: int = 5_000         # uniform-random actions before learning starts
    # Gradient steps per environment step; fractions space them out (DQN: 0.25).
    updates_per_step: float = 1.0
    eval_every: int = 10_000
    eval_episodes: int = 10
    checkpoint_every: int = 10_000
    keep_checkpoints: int = 2
    log_every: int = 1_000            # train.csv row period, in env steps
    # Every evaluation of a single-task online run: the critics' (and DisCor's Delta's) error
    # against the evaluation episodes' discounted returns-to-go (mc_* columns of eval.csv).
    mc_value_error: bool = True
    progress_bar: bool = True

    @classmethod
    def check(cls, t) -> None:
        for key in ("total_steps", "eval_every", "eval_episodes", "checkpoint_every", "keep_checkpoints", "log_every"):
            require(t[key] >= 1, f"trainer.{key} must be >= 1, got {t[key]}")
        for key in ("warmup_steps", "updates_per_step"):
            require(t[key] >= 0, f"trainer.{key} must be >= 0, got {t[key]}")


@dataclass
class LoggerConfig:
    name: str = "csv"
    # CSV is always written; wandb is an additional sink.
    wandb: bool = False
    wandb_project: str = "discor_platform"
    wandb_entity: Optional[str] = None
    wandb_mode: WandbMode = WandbMode.offline  # offline works without an account

    @classmethod
    def check(cls, lg) -> None:
        """wandb refuses, at its first call, project and entity names it cannot hold: say so before training."""
        if not lg.wandb:
            return
        for key in ("wandb_project", "wandb_entity"):
            name = lg[key]
            if name is None:
                continue
            bad = sorted(set(str(name)) & set(WANDB_NAME_FORBIDDEN))
            require(0 < len(str(name)) <= WANDB_NAME_MAX and not bad,
                    f"logger.{key} must be 1 to {WANDB_NAME_MAX} characters without any of "
                    f"{' '.join(WANDB_NAME_FORBIDDEN)} (wandb's rule), got {len(str(name))} characters"
                    f"{' with ' + ' '.join(bad) if bad else ''}")


@dataclass
class RunConfig:
    seed: int = 0
    # > 0: train seeds seed .. seed+K-1 together in one process (or a list of seeds): the
    # fused networks of run.py; each seed writes its own single-run directory.
    seeds: Any = 0
    device: Device = Device.cpu       # cpu | cuda | auto
    # where replay is sampled: auto (on a CUDA learner: its device, Atari's frames excepted;
    # else the host) | host | device (the learner's device: replay/device.py, Atari's frame
    # replay replay/device_frames.py; with uniform, PER, DisCor)
    replay_device: ReplayDevice = ReplayDevice.auto
    # hidden layers' arithmetic: fp32 | bf16 (autocast; outputs, losses, weights stay fp32)
    precision: Precision = Precision.fp32
    # torch.compile the SAC update's forward passes (off by default: ~10-30 s to compile,
    # needs a C++ compiler on CPU; benchmarks/update_speed.py measures when it pays)
    compile: bool = False
    # torch intra-op threads; 0 = chosen from the allocation and the load (threads.py).
    threads: int = 0
    deterministic: bool = True
    experiment: Optional[str] = None
    algo: Any = MISSING
    env: EnvConfig = MISSING
    trainer: TrainerConfig = MISSING
    logger: LoggerConfig = MISSING

    @classmethod
    def check(cls, cfg) -> None:
        """Its own top-level keys (the nodes below check themselves)."""
        require(0 <= cfg.threads <= MAX_THREADS,
                f"threads must be in [0, {MAX_THREADS}] (0 = chosen from the cores and their load), got {cfg.threads}")
        require(cfg.seed >= 0, f"seed must be >= 0 (numpy's generators take non-negative seeds), got {cfg.seed}")
        count = isinstance(cfg.seeds, int) and not isinstance(cfg.seeds, bool)
        last = cfg.seed + cfg.seeds - 1 if count else cfg.seed
        require(last < INT64, f"seed={cfg.seed} with seeds={cfg.seeds} trains seed {last}, which does not fit a 64-bit "
                              "integer (torch.manual_seed's range); choose a smaller seed")



def register() -> None:
    from hydra.core.config_store import ConfigStore

    cs = ConfigStore.instance()
    cs.store(name="run_schema", node=RunConfig)
    for name, node in ALGO_SCHEMAS.items():
        cs.store(group="algo", name=f"{name}_schema", node=node)
    for name, node in WEIGHTING_SCHEMAS.items():
        cs.store(group="algo/weighting", name=f"{name}_schema", node=node)
    cs.store(group="env", name="env_schema", node=EnvConfig)
    cs.store(group="env", name="tabular_env_schema", node=TabularEnvConfig)
    cs.store(group="env", name="atari_env_schema", node=AtariEnvConfig)
    cs.store(group="trainer", name="trainer_schema", node=TrainerConfig)
    cs.store(group="logger", name="logger_schema", node=LoggerConfig)
