"""The contracts between the parts, written down as ``typing.Protocol``s: what the loops call on
an agent, a training distribution, a data source and an evaluator, what DisCor asks of an agent,
and what ``loop.drive`` asks of a loop. tests/test_protocols.py checks every built-in against
them. Torch-free, so any part may import it for its annotations."""
from __future__ import annotations

from typing import Any, ContextManager, Dict, List, NamedTuple, Protocol, Tuple, runtime_checkable

Batch = Dict[str, Any]     # obs, action, reward, next_obs, terminated, discount (+ task): tensors
Metrics = Dict[str, Any]   # name -> tensor (a scalar, or per critic / per sample)


class Weighed(NamedTuple):
    """One learning step's weights and what was computed beside them for later in the same
    step, handed on by the loop instead of kept between calls (DisCor's next actions)."""
    weights: Any          # [B] or [n_critics, B] (a leading K for fused seeds)
    proposal: Any = None  # the agent's own value from proposing next actions, for agent.update's target
    carry: Any = None     # the weighting's own, for its observe (DisCor: Delta_bar(s', a3))

    @classmethod
    def of(cls, value) -> "Weighed":
        """What a weighting's ``weights`` returned, as a Weighed (bare weights: nothing else)."""
        return value if isinstance(value, cls) else cls(value)


@runtime_checkable
class Stateful(Protocol):
    """What a checkpoint reads and restores: every part below but the loop."""

    def state_dict(self) -> dict: ...
    def load_state_dict(self, state: dict) -> None: ...


@runtime_checkable
class Agent(Stateful, Protocol):
    """agents/: networks that act and learn. ``update``'s info holds scalar metrics plus the
    per-sample ``td_error`` [n_critics, B], ``q`` (before the update) [n_critics, B] and ``target`` [B]."""
    gamma: float

    def act(self, obs, deterministic: bool, step: int = 0): ...
    def update(self, batch: Batch, weights, proposal=None) -> Metrics: ...


@runtime_checkable
class ExactAgent(Stateful, Protocol):
    """Exact-mode FQI's agent (agents/fqi.py): fits Q_{k+1} to T Q_k over every (s, a)."""
    gamma: float
    temperature: float  # the Boltzmann policy's and the soft backup's alpha

    def act(self, obs, deterministic: bool, step: int = 0): ...
    def q_table(self, features=None): ...
    def targets(self): ...
    def predict(self): ...
    def fit(self, y, weights, refit=None): ...


@runtime_checkable
class DisCorAgent(Agent, Protocol):
    """What weighting/discor.py asks of an agent: error models of its critics' shape, its next
    actions a' ~ pi(.|s') (or pi itself where ``next_action_distribution``: DQN's exact sum),
    its arithmetic, and its target-update rule for the error models. ``propose_next_actions``
    returns (the next actions for Delta_bar, the agent's proposal for its update or None)."""
    n_critics: int
    q_lr: float
    next_action_distribution: bool
    resample_error_actions: bool  # fresh next actions for the weights and the error target (SAC)

    def compute(self) -> ContextManager: ...
    def make_error_model(self): ...
    def propose_next_actions(self, next_obs, shared: bool = False): ...
    def update_error_target(self, target, online) -> None: ...


@runtime_checkable
class Weighting(Stateful, Protocol):
    """The online loop's training distribution (weighting/base.py), called in this order each
    learning step; ``weights`` returns the weights, [B] or [n_critics, B] (with K fused seeds, a
    leading K), or a ``Weighed`` holding them with what the update and ``observe`` reuse."""
    equal_weights: bool

    def on_add(self, idx) -> None: ...
    def sample(self, replay, batch_size: int, rng, step: int): ...
    def weights(self, idx, batch: Batch, agent): ...
    def observe(self, idx, batch: Batch, info: Metrics, agent, carry=None) -> Metrics: ...


@runtime_checkable
class ExactWeighting(Stateful, Protocol):
    """Exact-mode FQI's distribution over every (s, a) (weighting/exact.py)."""
    equal_weights: bool
    refit: Any  # None, or (prediction, target) -> weights recomputed during the fit

    def distribution(self, target): ...
    def observe(self, info: Metrics) -> Metrics: ...


@runtime_checkable
class EnvSuite(Protocol):
    """A module of envs/ (discor_platform/envs/__init__.py's suites)."""
    ACTION_TYPE: Any   # "continuous" | "discrete" where the suite has one kind, else None
    HAS_SUCCESS: bool  # its episodes report success (MetaWorld)
    MULTI_TASK: bool   # env i is task i, with a task one-hot (MT10/MT50)
    TIME_LIMIT: int    # its own episode step limit where the env has none (Atari), else 0
    prepare: Any       # None, or (cfg, seed, run_dir) -> once-per-run work

    def check(self, cfg) -> None: ...
    def make(self, cfg, seed: int, train: bool, index: int = 0): ...


@runtime_checkable
class Source(Stateful, Protocol):
    """Where an online run's transitions come from (sources/online.py)."""

    def start(self) -> None: ...
    def obs_to_act(self, step: int): ...
    def collect(self, agent, step: int) -> Tuple[int, List, List]: ...
    def close(self) -> None: ...


@runtime_checkable
class Evaluator(Stateful, Protocol):
    """evaluation/: rows for eval.csv at a step, and the last mean return."""
    last_return: float

    def evaluate(self, agent, step: int) -> List[dict]: ...
    def close(self) -> None: ...


@runtime_checkable
class DrivenLoop(Protocol):
    """What loop.drive runs: online_loop.OnlineLoop, or a Loop such as exact FQI."""
    step: int
    total_steps: int
    t: Any                 # the trainer config (progress_bar)
    stop_signal: Any

    def begin(self) -> None: ...
    def install_signal_handlers(self) -> dict: ...
    def start_clock(self) -> None: ...
    def advance(self) -> None: ...
    def after_learning(self, prev: int, bar=None) -> None: ...
    def checkpoint(self) -> None: ...
    def log_partial(self, to_sinks: bool = True) -> None: ...


def call_mismatch(cls: type, protocol: type):
    """How ``cls`` fails to be called as the loops call ``protocol``'s methods on an instance
    (every parameter positional, in the protocol's order), as a phrase naming the method as bound
    (self taken), else None: a plug-in's override is checked before any compute, not at its first
    learning step. Nothing of ``cls`` is run: no instance is made, no property read."""
    import functools
    import inspect

    for name, spec in inspect.getmembers(protocol, inspect.isfunction):
        if name.startswith("_"):
            continue
        params = list(inspect.signature(spec).parameters)
        call = f"{name}({', '.join(params[1:])})"  # as bound: self is the loop's object
        raw = inspect.getattr_static(cls, name, None)
        if isinstance(raw, (property, functools.cached_property)):
            continue  # computed per instance: nothing to check without making one
        method = _bound(raw, cls)
        if method is None:
            return f"has no method {call}"
        try:
            own = inspect.signature(method)
        except (TypeError, ValueError):  # a callable without a signature (a builtin): nothing to check
            continue
        try:
            own.bind(*params[1:])
        except TypeError:
            bare = own.replace(parameters=[q.replace(annotation=q.empty) for q in own.parameters.values()],
                               return_annotation=own.empty)
            return f"has {name}{bare}, which cannot take the loop's call {call}"
    return None


_STAND_IN = object()  # what a method is bound to for its signature: no instance of the class is made


def _bound(raw, cls: type):
    """A class attribute as an instance has it (self or cls taken: a plain, static or class
    method, a partialmethod), or None where it is none or not callable."""
    try:
        bound = type(raw).__get__(raw, _STAND_IN, cls)
    except AttributeError:  # not a descriptor: the attribute itself
        bound = raw
    return bound if callable(bound) else None
