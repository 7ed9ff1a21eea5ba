"""Checks on a composed config that fail before any compute, each with a one-line message."""
from __future__ import annotations

import dataclasses
import functools
import math

from omegaconf import DictConfig, ListConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from discor_platform.config.errors import ConfigError, require as _require, unknown_key
from discor_platform.config.history import renamed_of
from discor_platform.config.schema import (INT64, ALGO_SCHEMAS, WEIGHTING_SCHEMAS, EnvConfig, LoggerConfig, RunConfig,
                                           TrainerConfig)


def check_known_keys(node: DictConfig, path: str = "") -> None:
    """Every key must be a field of the node's schema; catches `+typo=` additions too."""
    schema = OmegaConf.get_type(node)
    if not dataclasses.is_dataclass(schema):
        if "_target_" in node:  # a plug-in's node (its yaml names the class): the keys its class declares
            keys = _schema(node).keys
            fields = {"_target_", "name", *(keys or ())}
            unknown = [key for key in node.keys() if key not in fields] if keys is not None else []
            if unknown:
                raise ConfigError(unknown_key(f"{path}.{unknown[0]}", fields, where=path))
            return
        raise ConfigError(f"config node '{path or '<root>'}' has no schema; its yaml must name one in its defaults")
    fields = {f.name for f in dataclasses.fields(schema)}
    for key in node.keys():
        full = f"{path}.{key}" if path else str(key)
        if key not in fields:
            raise ConfigError(unknown_key(full, fields, where=path or "the top level", renamed=renamed_of(schema)))
        child = node._get_node(key)
        if isinstance(child, DictConfig) and not child._is_none() and not child._is_missing():
            check_known_keys(child, full)


def check_values(node, path: str = "") -> None:
    """Every value resolves (an interpolation such as ${oc.env:NAME} may not) and every number
    is finite (inf, 1e400 and nan train nothing but NaNs)."""
    keys = node.keys() if isinstance(node, DictConfig) else range(len(node))
    for key in keys:
        full = f"{path}.{key}" if path and isinstance(node, DictConfig) else f"{path}[{key}]" if path else str(key)
        try:
            value = node[key]
        except OmegaConfBaseException as err:
            raw = node._get_node(key)._value()
            reason = str(err).splitlines()[0]
            raise ConfigError(f"{full}={raw} does not resolve ({reason})") from None
        if isinstance(value, (DictConfig, ListConfig)):
            check_values(value, full)
        elif isinstance(value, float) and not math.isfinite(value):
            raise ConfigError(f"{full}={value} is not a finite number; every number of the configuration must be")
        elif isinstance(value, int) and not isinstance(value, bool) and not -INT64 <= value < INT64:
            raise ConfigError(f"{full}={value} does not fit a 64-bit integer (|value| < 2**63), which torch, numpy "
                              "and the logs store it in")


def check_names(cfg: DictConfig) -> None:
    """algo.name and algo.weighting.name say which settings were loaded (the report reads them):
    a name its group did not load would run one thing and record another."""
    for node, path, schemas, group in ((cfg.algo, "algo", ALGO_SCHEMAS, "algo"),
                                       (cfg.algo.weighting, "algo.weighting", WEIGHTING_SCHEMAS, "algo/weighting")):
        loaded = OmegaConf.get_type(node)
        if not dataclasses.is_dataclass(loaded):
            continue  # a plug-in's node: its name is its own
        owner = [name for name, schema in schemas.items() if schema is loaded]
        if owner and node.name not in owner:
            raise ConfigError(f"{path}.name={node.name} but {group}={owner[0]}'s settings are loaded; choose "
                              f"{group}={node.name} instead of renaming (valid names here: {', '.join(owner)})")


def check_ranges(cfg: DictConfig) -> None:
    """Each node's own ranges (its schema's ``check``), and the rules across nodes."""
    a = cfg.algo
    agent = _agent(a)
    _require(cfg.precision == "fp32" or agent.mixed_precision,
             f"precision={cfg.precision} is for the {' and '.join(_algos(lambda c: c.mixed_precision))} agents; "
             f"algo={a.name} computes in fp32")
    _require(not cfg.compile or agent.compilable,
             f"compile=true is for the {' and '.join(_algos(lambda c: c.compilable)).upper()} agents; "
             f"algo={a.name} runs eager")
    RunConfig.check(cfg)
    TrainerConfig.check(cfg.trainer)
    _schema(a).check(a)
    _schema(a.weighting).check(a.weighting, cfg.trainer.source)  # the keys one mode alone reads, too
    EnvConfig.check(cfg.env)
    LoggerConfig.check(cfg.logger)


def _agent(algo):
    """The agent class a run of ``algo`` builds: its ClassVars say what it supports (it imports torch)."""
    from hydra.utils import get_class

    return get_class(_schema(algo).agent_class)


def _algos(has):
    """The algorithms whose agent class ``has(cls)``, for a message listing them."""
    from hydra.utils import get_class

    return [name for name, c in ALGO_SCHEMAS.items() if has(get_class(c.agent_class))]


# Which built-in distributions run in one mode only, from the classes their schemas name
EXACT_ONLY_WEIGHTINGS = tuple(n for n, c in WEIGHTING_SCHEMAS.items() if c.sources == ("exact",))
SAMPLED_ONLY_WEIGHTINGS = tuple(n for n, c in WEIGHTING_SCHEMAS.items() if c.sources == ("online",))


def _weightings(has) -> str:
    """The built-in online distributions whose class ``has(cls)`` (the capability flags live on the
    classes, which import torch: read when a message lists them, not at import)."""
    from hydra.utils import get_class

    return ", ".join(n for n, c in WEIGHTING_SCHEMAS.items() if c.online_class and has(get_class(c.online_class)))


def _implementation(w, source: str):
    """The class that implements distribution ``w`` under ``source``: its ClassVars say what it needs
    and supports (a plug-in's is checked to be a distribution first, in one line)."""
    if w.get("_target_") is not None:
        return _schema(w)
    from discor_platform.weighting import implementation

    return implementation(w, source)


def _schema(node):
    """The class that checks a composed node's keys: its structured-config class (its yaml names
    it), or for a training distribution named by ``_target_`` the class it names, which derives
    from one of the package's (weighting/base.py's Weighting or weighting/exact.py's
    ExactWeighting) and so has their ClassVars and ``check``. What a run's parts support is said
    by the classes they are built from (_agent, _implementation)."""
    target = node.get("_target_") if OmegaConf.is_dict(node) else None
    if target is None:
        return OmegaConf.get_type(node)
    return _plugin(str(target))


@functools.lru_cache(maxsize=None)
def _plugin(target: str):
    """A plug-in distribution's class, imported and checked once (a refusal raises, and is not kept)."""
    from hydra.utils import get_class

    from discor_platform import protocols
    from discor_platform.weighting.base import Weighting
    from discor_platform.weighting.exact import ExactWeighting

    try:
        cls = get_class(target)
    except Exception as err:  # noqa: BLE001 (whatever the import raised: one line)
        raise ConfigError(f"algo.weighting._target_={target!r} cannot be imported ({type(err).__name__}: "
                          f"{str(err).splitlines()[0] if str(err) else 'no message'}); give module.Class "
                          "on the Python path") from None
    _require(isinstance(cls, type) and issubclass(cls, (Weighting, ExactWeighting)),
             f"algo.weighting._target_={target!r} is not a training distribution: derive it from "
             "discor_platform.weighting.base.Weighting (sampled mode, the online loop) or "
             "discor_platform.weighting.exact.ExactWeighting (exact mode)")
    mismatch = protocols.call_mismatch(cls, protocols.Weighting if issubclass(cls, Weighting)
                                       else protocols.ExactWeighting)
    if mismatch is not None:  # an observe without carry, say, would fail only at the first learning step
        raise ConfigError(f"algo.weighting._target_={target!r}: {cls.__name__} {mismatch} (docs/extending.md)")
    return cls


def check_sources(cfg: DictConfig) -> None:
    """Exact FQI needs an exact model (a tabular env) and the exact source, and vice versa;
    the model-based distributions need a tabular env, and some only exist in one mode."""
    algo, source, env, w = cfg.algo.name, cfg.trainer.source, cfg.env, cfg.algo.weighting
    tabular = env.suite == "tabular"
    if algo == "fqi" or source == "exact":
        _require(tabular, f"exact mode (mode=exact, or algo=fqi with trainer=exact) needs an exact model, but "
                          f"env={env.name} is not a tabular MDP (this run: algo={algo}, trainer.source={source}); "
                          f"tabular envs: {', '.join(_tabular_envs())}")
        # a preset's or a later choice of algo or trainer replaces mode=exact's: name what won
        _require(algo == "fqi" and source == "exact",
                 f"exact mode is mode=exact (algo=fqi with trainer=exact, both), but this run has algo={algo} with "
                 f"trainer.source={source}; for sampled mode on a tabular env use algo=dqn|per_dqn|discor_dqn with "
                 "the default trainer")
    sources = _schema(w).sources
    if "online" not in sources:
        what = " (a mixture of past on-policy visitations)" if w.name == "replay" else ""
        _require(source == "exact", f"algo/weighting={w.name}{what} is exact mode only (mode=exact); in "
                                    "sampled mode the replay buffer is algo/weighting=uniform")
    if "exact" not in sources:
        _require(source == "online", f"algo/weighting={w.name} is sampled mode only; exact mode's Unif(s, a) is "
                                     "algo/weighting=uniform")
    if _implementation(w, source).needs_model:
        _require(tabular, f"algo/weighting={w.name} needs the exact model of a tabular MDP (Q*, d^pi or state "
                          f"counts), but env={env.name} has none; valid choices here: "
                          f"{_weightings(lambda c: not c.needs_model)}")


def _tabular_envs():
    from discor_platform.tabular import MDP_NAMES

    return MDP_NAMES


def check_compatible(cfg: DictConfig) -> None:
    algo, env = cfg.algo.name, cfg.env
    allowed = _agent(cfg.algo).action_types
    if env.action_type not in allowed:
        fits = sorted(_algos(lambda c: env.action_type in c.action_types))
        raise ConfigError(
            f"algo={algo} needs a {' or '.join(allowed)} action space but env={env.name} is "
            f"{env.action_type}; algorithms for {env.action_type} actions: {', '.join(fits) or 'none yet'}"
        )
    # CUDA itself is checked in the process that trains (device.check_in_job): a sweep's login node may have none
    from discor_platform.device import check_cublas_config

    check_cublas_config(bool(cfg.deterministic), str(cfg.device))
    check_sources(cfg)
    check_seeds(cfg)
    check_replay_device(cfg)
    from discor_platform.envs import check_env_config

    check_env_config(env)


def device_replay_unsupported(cfg: DictConfig) -> str | None:
    """Why this run's replay cannot live on the learner's device (None: it can)."""
    if cfg.trainer.source == "exact":
        return "exact mode (mode=exact) has no replay buffer"
    if not _implementation(cfg.algo.weighting, "online").on_device:
        return (f"algo.weighting={cfg.algo.weighting.name} samples on the host; on the device: "
                f"{_weightings(lambda c: c.on_device)}")
    return None


def check_replay_device(cfg: DictConfig) -> None:
    if cfg.replay_device == "device":
        why = device_replay_unsupported(cfg)
        _require(why is None, f"replay_device=device: {why}; valid choices here: auto, host")


def check_seeds(cfg: DictConfig) -> None:
    """``seeds``: a count K >= 0 or a list of distinct seeds, for what run.py can fuse."""
    seeds = cfg.seeds
    if isinstance(seeds, bool) or not (isinstance(seeds, int) or OmegaConf.is_list(seeds)):
        raise ConfigError(f"seeds={seeds!r}: give a count (seeds=4: seed .. seed+3) or a list (seeds=[1,5,9])")
    if isinstance(seeds, int):
        _require(seeds >= 0, f"seeds must be >= 0 (0: one run of seed), got {seeds}")
        if seeds == 0:
            return
    else:
        ok = len(seeds) > 0 and all(isinstance(s, int) and not isinstance(s, bool) for s in seeds)
        _require(ok, f"seeds={list(seeds)}: a list of seeds needs integers, at least one")
        _require(all(s >= 0 for s in seeds), f"seeds={list(seeds)}: every seed must be >= 0")
        _require(len(set(seeds)) == len(seeds), f"seeds={list(seeds)} repeats a seed")
    algo = cfg.algo
    _require(_agent(algo).fusable,
             f"seeds= trains several seeds in one process for the "
             f"{' and '.join(a.upper() for a in _algos(lambda c: c.fusable))} agents; "
             f"algo={algo.name} runs one seed per process: sweep it with -m seed=0,1,2,3")
    _require(_implementation(algo.weighting, cfg.trainer.source).fusable,
             f"seeds= supports the weightings {_weightings(lambda c: c.fusable)}; got "
             f"algo.weighting={algo.weighting.name}")


def validate(cfg: DictConfig) -> None:
    check_values(cfg)
    check_known_keys(cfg)
    check_names(cfg)
    check_ranges(cfg)
    check_compatible(cfg)
