"""The algorithms' structured-config schemas (algo/): the yaml files under conf/algo/ hold
values, these hold types, ranges (``check``) and the agent class each builds (which says what it
supports: action spaces, fused seeds, compile, bf16). Every
knob is documented here once; config/schema.py registers them."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar, List, Optional

from omegaconf import MISSING

from discor_platform.config.choices import DQNOptimizer, ErrorNextAction, FQINetwork, FQIOptimizer
from discor_platform.config.errors import require


def _positive(a, *keys) -> None:
    for key in keys:
        require(a[key] > 0, f"algo.{key} must be > 0, got {a[key]}")


@dataclass
class AlgoConfig:
    name: str = MISSING
    # module.Class of the agent, built by its ``build`` (not a config key); what the agent supports
    # (action_types, fusable, compilable, mixed_precision) that class says (config/validate.py reads it)
    agent_class: ClassVar[str] = ""
    gamma: float = 0.99
    # Hidden layer widths shared by the actor and the critics.
    hidden_sizes: List[int] = field(default_factory=lambda: [256, 256])
    weighting: Any = MISSING

    @classmethod
    def check(cls, a) -> None:
        """Ranges of its own keys (config/validate.py calls it before any compute): ConfigError in
        one line. A subclass checks its keys after its parent's (``super().check(a)``)."""
        require(len(a.hidden_sizes) >= 1 and all(h >= 1 for h in a.hidden_sizes),
                f"algo.hidden_sizes must be a non-empty list of positive widths, got {list(a.hidden_sizes)}")
        require(0.0 <= a.gamma < 1.0, f"algo.gamma must be in [0, 1), got {a.gamma}")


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
        super().check(a)
        require(a.n_step >= 1, f"algo.n_step must be >= 1, got {a.n_step}")
        require(a.batch_size >= 1, f"algo.batch_size must be >= 1, got {a.batch_size}")
        require(a.replay_size >= a.batch_size,
                f"algo.replay_size ({a.replay_size}) must be >= algo.batch_size ({a.batch_size})")
        require(a.frame_slack >= 0, f"algo.frame_slack must be >= 0, got {a.frame_slack}")


@dataclass
class SACConfig(OnlineAlgoConfig):
    name: str = "sac"
    agent_class: ClassVar[str] = "discor_platform.agents.sac.SAC"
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
        require(0.0 < a.target_update_rate <= 1.0,
                f"algo.target_update_rate must be in (0, 1], got {a.target_update_rate}")
        _positive(a, "actor_lr", "critic_lr", "alpha_lr", "init_alpha")
        require(a.log_std_min < a.log_std_max,
                f"algo.log_std_min ({a.log_std_min}) must be < algo.log_std_max ({a.log_std_max})")


@dataclass
class DQNConfig(OnlineAlgoConfig):
    """DQN with the Dopamine Nature-DQN defaults (an MLP for vector observations)."""
    name: str = "dqn"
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
        _positive(a, "lr", "target_update_period")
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
    """Exact fitted Q-iteration on a tabular MDP (Fu et al. 2019): needs trainer=exact (mode=exact);
    trainer.total_steps counts FQI iterations. Defaults: tabular.md sections 5 and 9."""
    name: str = "fqi"
    agent_class: ClassVar[str] = "discor_platform.agents.fqi.FQI"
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
        super().check(a)
        _positive(a, "lr")
        require(a.alpha >= 0, f"algo.alpha must be >= 0, got {a.alpha}")
        require(a.max_project_steps >= 1, f"algo.max_project_steps must be >= 1, got {a.max_project_steps}")
        require(0 <= a.min_project_steps <= a.max_project_steps,
                f"algo.min_project_steps ({a.min_project_steps}) must be in [0, algo.max_project_steps "
                f"({a.max_project_steps})]")
        for key in ("atol", "rtol"):
            require(a[key] >= 0, f"algo.{key} must be >= 0, got {a[key]}")
        require(a.weight_refresh_every >= 1, f"algo.weight_refresh_every must be >= 1, got {a.weight_refresh_every}")


ALGO_SCHEMAS = {"sac": SACConfig, "dqn": DQNConfig, "fqi": FQIConfig}
