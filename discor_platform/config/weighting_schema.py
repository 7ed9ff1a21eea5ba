"""The structured-config schemas of the training distributions (algo/weighting): the yaml
files under conf/algo/weighting/ hold values, these hold types and ranges, and each names the
classes that implement it, whose ClassVars say what it needs and supports (weighting/base.py).
Every knob is documented here once; a schema defined here is registered by its ``name``."""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Optional, Tuple

from omegaconf import MISSING

from discor_platform.config.choices import (CriticReduce, DeltaInit, ErrorOutput, ExactBase, NextActions,
                                             NStepDiscount, TauRule)
from discor_platform.config.errors import require


@dataclass
class WeightingConfig:
    """The training distribution: how batches are drawn and weighted. The ClassVars name the
    classes that implement it (they are not config keys); what it needs and supports (a tabular
    model, the device replay, fused seeds) is said by those classes (weighting/base.py)."""
    name: str = MISSING
    # trainer.source it may run with: the modes it names a class for (derived below, from
    # online_class and exact_class); a plug-in's is its base class's (weighting/base.py, exact.py)
    sources: ClassVar[Tuple[str, ...]] = ("exact", "online")
    # The classes that implement it (module.Class, built by their ``build``): in the online
    # loop (sampled mode) and in exact-mode FQI; None where ``sources`` leaves that mode out.
    online_class: ClassVar[Optional[str]] = None
    exact_class: ClassVar[Optional[str]] = None

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        cls.sources = tuple(mode for mode, impl in (("exact", cls.exact_class), ("online", cls.online_class)) if impl)

    @classmethod
    def check(cls, w, source: str) -> None:
        """Its own keys' ranges, and the keys that only one ``source`` (trainer.source) reads:
        ConfigError in one line (config/validate.py calls it before any compute)."""


@dataclass
class UniformWeightingConfig(WeightingConfig):
    """Standard replay: uniform sampling, every weight 1/B."""
    name: str = "uniform"
    online_class: ClassVar[Optional[str]] = "discor_platform.weighting.uniform.Uniform"
    exact_class: ClassVar[Optional[str]] = "discor_platform.weighting.exact.ExactUniform"


@dataclass
class PERConfig(WeightingConfig):
    """Prioritized replay (Schaul et al. 2015), proportional variant. In tabular exact mode
    (algo=fqi) it is Fu et al.'s PER-like weighting instead: w proportional to |f - y| over
    all (s, a), exponent 1, no importance correction; these fields are then unused."""
    name: str = "per"
    # its priorities on the device (DevicePER) beside a DeviceReplay: PER.build chooses
    online_class: ClassVar[Optional[str]] = "discor_platform.weighting.per.PER"
    exact_class: ClassVar[Optional[str]] = "discor_platform.weighting.exact.ExactPER"
    alpha: float = 0.6            # priority = (|delta| + eps)^alpha
    beta0: float = 0.4            # importance-weight exponent at the start
    anneal_beta: bool = True      # beta0 -> 1 linearly; false keeps beta = beta0 (Dopamine)
    # Env steps over which beta reaches 1; None: the whole run (trainer.total_steps).
    beta_anneal_steps: Optional[int] = None
    eps: float = 1e-6
    # Twin critics: one priority from the mean (or max) of their |delta|.
    critic_reduce: CriticReduce = CriticReduce.mean

    @classmethod
    def check(cls, w, source: str) -> None:
        require(w.alpha >= 0, f"algo.weighting.alpha must be >= 0, got {w.alpha}")
        require(0.0 <= w.beta0 <= 1.0, f"algo.weighting.beta0 must be in [0, 1], got {w.beta0}")
        require(w.eps > 0, f"algo.weighting.eps must be > 0, got {w.eps}")
        require(w.beta_anneal_steps is None or w.beta_anneal_steps >= 1,
                f"algo.weighting.beta_anneal_steps must be >= 1 or null, got {w.beta_anneal_steps}")


@dataclass
class DisCorConfig(WeightingConfig):
    """DisCor (Kumar et al. 2020, Algorithm 3): weights exp(-gamma (1-d) Delta_bar(s', a') / tau)."""
    name: str = "discor"
    online_class: ClassVar[Optional[str]] = "discor_platform.weighting.discor.DisCor"
    exact_class: ClassVar[Optional[str]] = "discor_platform.weighting.exact.ExactDisCor"
    tau_init: float = 10.0
    # EMA rate of tau towards the batch mean of Delta(s, a); the paper uses the
    # target-update rate, 0.005. Tabular exact mode: per FQI iteration (one iteration, one update).
    tau_rate: float = 0.005
    fixed_tau: bool = False       # ablation: keep tau = tau_init (the paper: worse)
    # moving_average: the paper's rule for every experiment (App. H.2, Alg. 3 line 11), tau <-
    # (1 - tau_rate) tau + tau_rate mean(Delta); mean_exponent (tabular only): the mean of the
    # exponent's argument gamma P^pi Delta, this project's earlier tabular rule (weighting/temperature.py).
    tau_rule: TauRule = TauRule.moving_average
    use_online_error_model: bool = False  # ablation: Delta instead of Delta_bar in the weights
    uniform_warmup_updates: int = 0       # uniform weights for the first N learning steps
    output: ErrorOutput = ErrorOutput.linear  # linear | softplus | relu: the error model's output transform
    # None: the Q-function's learning rate (App. H.2).
    lr: Optional[float] = None
    # With n-step returns, bootstrap the error with gamma^n (power) or plain gamma.
    nstep_discount: NStepDiscount = NStepDiscount.power
    # Tabular exact mode only: the base distribution b that the weights re-weight. uniform:
    # Unif(s, a), App. F.1's "provided with all transitions in the replay buffer and simply
    # chooses a weighting on them"; replay: Algorithm 1's buffer mu, here the mean of all
    # past d^{pi_j} (exact mode's `replay`). The paper does not settle it (tabular.md s. 7).
    exact_base: ExactBase = ExactBase.uniform
    # Tabular exact mode only: Delta_0. zero: Algorithm 1's Delta_0 = 0; true_error: the true
    # initial error |Q_0 - Q*| (a diagnostic, it needs Q*): is Delta_0 = 0 what DisCor lacks?
    # reward_bound: an upper bound on |Q_0 - Q*| from R, gamma and alpha alone (no Q*).
    delta_init: DeltaInit = DeltaInit.zero
    # SAC: the next actions a' ~ pi(.|s') at which Delta_bar(s', a') enters the weights and the
    # error target. shared: the critic target's own a' serves both (the paper's E_{a'~pi}; one
    # actor pass and one B-row Delta_bar pass); independent: two fresh samples a'', a''' besides
    # it (what the public ports do). DQN takes pi(.|s') exactly, so both read the same there.
    next_actions: NextActions = NextActions.independent

    @classmethod
    def check_temperature(cls, w) -> None:
        require(w.tau_init > 0, f"algo.weighting.tau_init must be > 0, got {w.tau_init}")
        require(not (w.fixed_tau and w.tau_rule == "mean_exponent"),
                "algo.weighting.fixed_tau=true keeps tau = tau_init; it contradicts tau_rule=mean_exponent "
                "(choose one: fixed_tau=true, or tau_rule=moving_average|mean_exponent)")
        require(0.0 <= w.tau_rate <= 1.0, f"algo.weighting.tau_rate must be in [0, 1], got {w.tau_rate}")
        require(w.uniform_warmup_updates >= 0, "algo.weighting.uniform_warmup_updates must be >= 0")
        require(w.lr is None or w.lr > 0, f"algo.weighting.lr must be > 0 or null, got {w.lr}")

    @classmethod
    def check(cls, w, source: str) -> None:
        cls.check_temperature(w)
        if source == "online":
            require(w.exact_base == "uniform", "algo.weighting.exact_base is exact mode only (mode=exact); "
                                               "online DisCor re-weights its replay batches")
            require(w.delta_init == "zero", f"algo.weighting.delta_init={w.delta_init} is exact mode only "
                                            "(mode=exact): it needs the MDP's model; online DisCor learns its "
                                            "error model")
            require(w.tau_rule == "moving_average", "algo.weighting.tau_rule=mean_exponent is tabular only (exact "
                                                    "mode, or the sampled discor_oracle); online DisCor's tau is the "
                                                    "paper's moving average (valid choices here: moving_average)")


@dataclass
class DisCorOracleConfig(DisCorConfig):
    """DisCor with the true error |Q_k - Q*| in place of Delta_k (tabular only: needs Q*).
    Exact mode uses tau_init / fixed_tau; the error-model fields are unused."""
    name: str = "discor_oracle"
    online_class: ClassVar[Optional[str]] = "discor_platform.weighting.tabular_sampled.OracleSampled"
    exact_class: ClassVar[Optional[str]] = "discor_platform.weighting.exact.ExactOracle"

    @classmethod
    def check(cls, w, source: str) -> None:
        cls.check_temperature(w)  # its error-model fields are unused: no mode-only keys


@dataclass
class OnPolicyConfig(WeightingConfig):
    """Tabular: d^{pi_k}, the T-step visitation of the current Boltzmann policy (exact mode:
    over all (s, a); sampled mode: batch weights d^{pi_k}(s, a) / mu(s, a))."""
    name: str = "onpolicy"
    online_class: ClassVar[Optional[str]] = "discor_platform.weighting.tabular_sampled.OnPolicySampled"
    exact_class: ClassVar[Optional[str]] = "discor_platform.weighting.exact.OnPolicy"
    states_only: bool = False     # w(s, a) = d(s) (Fu et al.'s weight_states_only)

    @classmethod
    def check(cls, w, source: str) -> None:
        require(source == "exact" or not w.states_only, "algo.weighting.states_only is exact mode only")


@dataclass
class UniformSAConfig(WeightingConfig):
    """Tabular sampled mode: Unif(s, a), batch weights 1 / mu(s, a) (the buffer's empirical
    distribution). In exact mode Unif(s, a) is ``uniform``."""
    name: str = "uniform_sa"
    online_class: ClassVar[Optional[str]] = "discor_platform.weighting.tabular_sampled.UniformSASampled"


@dataclass
class ReplayMixtureConfig(WeightingConfig):
    """Tabular exact mode: the mean of all past on-policy visitations (an infinite replay)."""
    name: str = "replay"
    exact_class: ClassVar[Optional[str]] = "discor_platform.weighting.exact.ReplayMixture"
    window: Optional[int] = None  # average only the last N iterations (Fu et al.'s buffer10: 10)
    states_only: bool = False

    @classmethod
    def check(cls, w, source: str) -> None:
        require(w.window is None or w.window >= 1, f"algo.weighting.window must be >= 1 or null, got {w.window}")


def _by_name(schema):
    """Every schema derived from ``schema``, by its ``name`` (its yaml's file name), in definition order."""
    for sub in schema.__subclasses__():
        yield sub.__dataclass_fields__["name"].default, sub
        yield from _by_name(sub)


def _registry(schema) -> dict:
    found = {}
    for name, sub in _by_name(schema):
        if name in found:  # a subclass that kept its parent's name would replace it silently
            raise TypeError(f"the weighting schemas {found[name].__name__} and {sub.__name__} are both named "
                            f"{name!r}: give each its own name")
        found[name] = sub
    return found


# the schemas config/schema.py registers (algo/weighting/<name>_schema): no list to keep by hand
WEIGHTING_SCHEMAS = _registry(WeightingConfig)
