"""Structured config schemas: the yaml files under conf/ hold values, these hold types
(the training distributions' in weighting_schema.py).

Each yaml names its schema in its defaults list (e.g. ``- sac_schema``); the schemas are
registered in Hydra's ConfigStore by :func:`register`. Every knob is documented here once.

The paper's symbols: gamma is ``algo.gamma``; DisCor's temperature tau is
``algo.weighting.tau_init`` (with ``tau_rate``, ``fixed_tau``) and nothing else is called tau (SAC's
Polyak rate is ``target_update_rate``); the entropy weight alpha is SAC's ``init_alpha`` /
``learn_alpha`` and, fixed, DQN's and tabular FQI's ``alpha`` (formerly ``soft_temperature``); PER's
priority exponent alpha (Schaul et al.) is ``algo.weighting.alpha``, inside PER's own node.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar, List, Optional, Tuple

from omegaconf import MISSING

from discor_platform.config.choices import (
    Device, DQNOptimizer, ErrorNextAction, FQINetwork, FQIOptimizer, Precision, ReplayDevice, Source, WandbMode)
from discor_platform.config.errors import require

from discor_platform.config.weighting_schema import (  # noqa: F401  (re-exported: one place to import from)
    WEIGHTING_SCHEMAS, DisCorConfig, DisCorOracleConfig, OnPolicyConfig, PERConfig, ReplayMixtureConfig,
    UniformSAConfig, UniformWeightingConfig, WeightingConfig)


@dataclass
class AlgoConfig:
    name: str = MISSING
    # What the agent supports (config/validate.py reads them; not config keys).
    action_types: ClassVar[Tuple[str, ...]] = ()  # the action spaces it can act in
    fusable: ClassVar[bool] = False               # seeds= can stack its seeds' networks
    agent_class: ClassVar[str] = ""               # module.Class of the agent, built by its ``build``
    compilable: ClassVar[bool] = False            # compile=true can torch.compile its update
    mixed_precision: ClassVar[bool] = True        # precision=bf16 (autocast) applies to it
    gamma: float = 0.99
    # Hidden layer widths shared by the actor and the critics.
    hidden_sizes: List[int] = field(default_factory=lambda: [256, 256])
    weighting: Any = MISSING

    @classmethod
    def check(cls, a) -> None:
        """Ranges of its own keys, beyond those every algorithm shares (config/validate.py):
        ConfigError in one line."""


@dataclass
class OnlineAlgoConfig(AlgoConfig):
    """An agent trained from a replay of collected transitions (SAC, DQN)."""
    batch_size: int = 256
    replay_size: int = 1_000_000
    # n-step returns: targets sum n discounted rewards and bootstrap with gamma^n.
    n_step: int = 1
    # Multi-task envs (MT10/MT50): each batch takes B / T transitions from every task's
    # replay ring instead of B uniform over all. It shapes the uniform draws of uniform
    # replay and DisCor; PER draws by priority over all tasks' transitions regardless.
    task_balanced: bool = False
    # Image observations (Atari): frame slots beyond one per transition, as a fraction of
    # the capacity, for each episode's first frames (stacks are assembled at sampling time).
    frame_slack: float = 0.0625

    @classmethod
    def check(cls, a) -> None:
        require(a.n_step >= 1, f"algo.n_step must be >= 1, got {a.n_step}")
        require(a.batch_size >= 1, f"algo.batch_size must be >= 1, got {a.batch_size}")
        require(a.replay_size >= a.batch_size,
                f"algo.replay_size ({a.replay_size}) must be >= algo.batch_size ({a.batch_size})")
        require(a.frame_slack >= 0, f"algo.frame_slack must be >= 0, got {a.frame_slack}")


@dataclass
class SACConfig(OnlineAlgoConfig):
    name: str = "sac"
    action_types: ClassVar[Tuple[str, ...]] = ("continuous",)
    fusable: ClassVar[bool] = True
    agent_class: ClassVar[str] = "discor_platform.agents.sac.SAC"
    compilable: ClassVar[bool] = True
    actor_lr: float = 3e-4
    critic_lr: float = 3e-4
    alpha_lr: float = 3e-4
    # Polyak rate of the target critics (SAC's tau; here tau is DisCor's temperature alone)
    target_update_rate: float = 0.005
    init_alpha: float = 1.0
    learn_alpha: bool = True
    # None: the usual -|A| heuristic.
    target_entropy: Optional[float] = None
    log_std_min: float = -20.0
    log_std_max: float = 2.0
    # Multi-task envs: one learned entropy temperature per task (MT-SAC); false: one shared.
    per_task_alpha: bool = True

    @classmethod
    def check(cls, a) -> None:
        super().check(a)
        require(a.log_std_min < a.log_std_max,
                f"algo.log_std_min ({a.log_std_min}) must be < algo.log_std_max ({a.log_std_max})")


@dataclass
class DQNConfig(OnlineAlgoConfig):
    """DQN with the Dopamine Nature-DQN defaults (an MLP for vector observations)."""
    name: str = "dqn"
    action_types: ClassVar[Tuple[str, ...]] = ("discrete",)
    fusable: ClassVar[bool] = True
    agent_class: ClassVar[str] = "discor_platform.agents.dqn.DQN"
    batch_size: int = 32
    hidden_sizes: List[int] = field(default_factory=lambda: [512])
    # rmsprop: Dopamine's (TF1: centred, decay 0.95, eps 1e-5 inside the square root, mean
    # square from 1; agents/rmsprop.py) | rmsprop_torch: torch's RMSprop (eps outside the
    # root, mean square from 0), same decay and eps | adam
    optimizer: DQNOptimizer = DQNOptimizer.rmsprop
    lr: float = 2.5e-4            # the paper's "0.0025" is a typo for 0.00025
    rms_decay: float = 0.95
    rms_eps: float = 1e-5
    adam_eps: float = 1.5e-4
    huber: bool = True            # Huber (delta 1) loss; false: squared error
    double: bool = False
    # Hard copy of the target every this many gradient updates (Dopamine: 8000 agent
    # steps at one update per 4 steps = 2000 updates).
    target_update_period: int = 2000
    eps_start: float = 1.0
    eps_end: float = 0.01
    eps_decay_steps: int = 250_000  # env steps after the warm-up
    eval_eps: float = 0.001
    # Entropy weight alpha > 0: soft (entropy-regularised) targets and a Boltzmann policy
    # at this temperature; 0: greedy targets and an epsilon-greedy policy.
    alpha: float = 0.0
    # DisCor's next action a' in E_{a'~pi(.|s')} Delta_bar(s', a'), for its weights and its
    # error target. The paper says two things: Algorithm 1 (generic ADP) writes
    # argmax_a Q_{k-1}(s', a), the previous iterate, i.e. the target network (target);
    # Algorithm 3 (deep RL) writes E_{a~pi(.|s')}, and App. H.1: "in a discrete action
    # domain, the policy is just given by a greedy maximization of the online Q-network"
    # (online). Greedy, or Boltzmann at alpha > 0, then summed over actions exactly.
    error_next_action: ErrorNextAction = ErrorNextAction.online

    @classmethod
    def check(cls, a) -> None:
        super().check(a)
        for key in ("eps_start", "eps_end", "eval_eps"):
            require(0.0 <= a[key] <= 1.0, f"algo.{key} must be in [0, 1], got {a[key]}")
        require(a.eps_end <= a.eps_start, f"algo.eps_end ({a.eps_end}) must be <= algo.eps_start ({a.eps_start}): "
                                          "epsilon decays from eps_start to eps_end")
        require(a.eps_decay_steps >= 0, f"algo.eps_decay_steps must be >= 0, got {a.eps_decay_steps}")
        require(0.0 <= a.rms_decay < 1.0, f"algo.rms_decay must be in [0, 1), got {a.rms_decay}")
        for key in ("rms_eps", "adam_eps"):
            require(a[key] > 0, f"algo.{key} must be > 0, got {a[key]}")
        require(a.alpha >= 0, f"algo.alpha must be >= 0, got {a.alpha}")


@dataclass
class FQIConfig(AlgoConfig):
    """Exact fitted Q-iteration on a tabular MDP (Fu et al. 2019): needs trainer=exact;
    trainer.total_steps counts FQI iterations. Defaults: tabular.md sections 5 and 9."""
    name: str = "fqi"
    action_types: ClassVar[Tuple[str, ...]] = ("discrete",)
    agent_class: ClassVar[str] = "discor_platform.agents.fqi.FQI"
    mixed_precision: ClassVar[bool] = False       # computes in fp32
    gamma: float = 0.95
    hidden_sizes: List[int] = field(default_factory=lambda: [256, 256])
    network: FQINetwork = FQINetwork.mlp  # mlp on the features | tabular (a linear layer on a one-hot of s)
    lr: float = 5e-3              # kept across iterations, as is the optimiser's state
    optimizer: FQIOptimizer = FQIOptimizer.adam  # adam | rmsprop (torch defaults besides lr)
    huber: bool = False           # Huber (delta 1) projection loss; false: squared error (Fu et al.)
    # Entropy weight alpha of the soft backup and of the Boltzmann policy (Q* uses the same).
    alpha: float = 0.01
    max_project_steps: int = 300
    min_project_steps: int = 10
    atol: float = 1e-8
    rtol: float = 1e-5
    # Fu et al.'s RtolStop never clears its flag: after the first relative-change stop every
    # later fit takes 11 steps. True reproduces the original; false resets it per iteration.
    legacy_rtol_latch: bool = True
    weight_refresh_every: int = 5  # fit-dependent weights (per) are recomputed this often

    @classmethod
    def check(cls, a) -> None:
        require(a.alpha >= 0, f"algo.alpha must be >= 0, got {a.alpha}")
        require(a.max_project_steps >= 1, f"algo.max_project_steps must be >= 1, got {a.max_project_steps}")
        require(0 <= a.min_project_steps <= a.max_project_steps,
                f"algo.min_project_steps ({a.min_project_steps}) must be in [0, algo.max_project_steps "
                f"({a.max_project_steps})]")
        for key in ("atol", "rtol"):
            require(a[key] >= 0, f"algo.{key} must be >= 0, got {a[key]}")
        require(a.weight_refresh_every >= 1, f"algo.weight_refresh_every must be >= 1, got {a.weight_refresh_every}")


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


@dataclass
class LoggerConfig:
    name: str = "csv"
    # CSV is always written; wandb is an additional sink.
    wandb: bool = False
    wandb_project: str = "discor_platform"
    wandb_entity: Optional[str] = None
    wandb_mode: WandbMode = WandbMode.offline  # offline works without an account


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


ALGO_SCHEMAS = {"sac": SACConfig, "dqn": DQNConfig, "fqi": FQIConfig}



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
