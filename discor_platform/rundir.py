"""Run directories: where a configuration's run lives, and whether a directory may be
resumed by it. The path is a pure function of the configuration, so re-running a command
resumes its run; a directory made by another configuration is refused, never mixed."""
from __future__ import annotations

import hashlib
import os
import re
from pathlib import Path
from typing import Iterable, List

from omegaconf import DictConfig, ListConfig, OmegaConf

from discor_platform.config.errors import ConfigError

# Overrides named in the path itself, and settings that cannot change a run's results
# (how often it is saved, how it reports): neither goes into the hash or the identity.
_NAMED = {"experiment", "env", "algo", "seed"}
# Env values named in the path too, after the env choice (env_label), not hashed.
ENV_NAMED = ("env.task", "env.game", "env.id")
# ``seeds``: a seed trained beside others (run.py) is the same run as that seed alone.
_NOT_IDENTITY = ("trainer.progress_bar", "trainer.checkpoint_every", "trainer.keep_checkpoints",
                 "trainer.mc_value_error", "logger", "threads", "seeds")
# Part of a run's name (device=cpu,cuda are two runs), but a run directory may be resumed with
# another: a GPU checkpoint on a CPU node continues the run (rng_state.py), run.json lists its devices.
RESUMES_ELSEWHERE = ("device",)
# Outside the identity (they change no result), but they decide a log's columns where they
# apply (lifecycle.log_layout_keys says where): a resume keeps them there.
SHAPES_LOGS = {"trainer.mc_value_error": "eval.csv"}


def _override_key(override: str) -> str:
    return override.split("=", 1)[0].lstrip("+~")


def _spelled_out(overrides: List[str]) -> List[str]:
    """``mode=exact`` as the pair it chooses (conf/mode/exact.yaml): algo=fqi is in the path,
    trainer=exact goes into the hash, so either spelling finds the same run directory."""
    modes = [o for o in overrides if _override_key(o) == "mode" and o.split("=", 1)[-1].strip("'\"") == "exact"]
    rest = [o for o in overrides if o not in modes]
    if modes and not any(_override_key(o) == "trainer" for o in rest):
        rest.append("trainer=exact")
    return rest


def without_seed(overrides: Iterable[str]) -> List[str]:
    """The overrides less ``seed=`` and ``seeds=`` (a seed's own command, a configuration's)."""
    return [str(o) for o in overrides if _override_key(str(o)) not in ("seed", "seeds")]


def _is_identity(key: str) -> bool:
    return not any(key == k or key.startswith(k + ".") or key.startswith(k + "/") for k in _NOT_IDENTITY)


def _env_values(overrides: Iterable[str]) -> dict:
    """The ENV_NAMED values the overrides set (quotes dropped)."""
    values = {}
    for o in overrides:
        key = _override_key(o)
        if key in ENV_NAMED and "=" in o and not o.startswith("~"):
            values[key] = o.split("=", 1)[1].strip("'\"")
    return values


def env_label(choice, overrides: Iterable[str]) -> str:
    """The env as runs are named and reported: the env choice, then the task, game or id the
    overrides give it (``env=mt1 env.task=door-open-v3``: ``mt1-door-open-v3``)."""
    values = _env_values(overrides)
    return "-".join([str(choice)] + [re.sub(r"[^A-Za-z0-9._-]+", "_", values[k]) for k in ENV_NAMED if k in values])


def _name(choices, overrides, seed, named_env: bool) -> str:
    named = _NAMED | (set(ENV_NAMED) if named_env else set())
    extra = sorted(o for o in _spelled_out(overrides)
                   if _override_key(o) not in named and not _override_key(o).startswith("hydra")
                   and _is_identity(_override_key(o)))
    algo = str(choices["algo"])
    if extra:
        algo += "-" + hashlib.sha1("\n".join(extra).encode()).hexdigest()[:8]
    env = env_label(choices["env"], overrides) if named_env else str(choices["env"])
    experiment = choices.get("experiment") or "default"
    return os.path.abspath(os.path.join("results", "runs", str(experiment), env, algo, f"seed{seed}"))


def run_dir_name(choices: DictConfig, overrides: Iterable[str], seed, seeds=0, named_env: bool = True) -> str:
    """The run directory of ``seed``. A ``seeds=[a, b, ...]`` job gets seed a's, its first
    seed's (so Hydra's files for the job land in a directory of the group). ``named_env=False``:
    the name a run had before task, game and id were named in the path (config/history.py migrates)."""
    if isinstance(seeds, (list, ListConfig)) and seeds and isinstance(seeds[0], int):
        seed = seeds[0]
    overrides = list(overrides)
    if not named_env:
        return _name(choices, overrides, seed, named_env=False)
    path = _name(choices, overrides, seed, named_env=True)
    if _env_values(overrides) and not os.path.exists(path):
        # A run made before its task/game/id was named in the path (in the hash then) keeps
        # its directory, so the same command still resumes it.
        legacy = _name(choices, overrides, seed, named_env=False)
        if os.path.exists(legacy):
            return legacy
    return path


def register_resolver() -> None:
    if not OmegaConf.has_resolver("discor_run_dir"):
        OmegaConf.register_new_resolver("discor_run_dir", run_dir_name)


def identity(cfg) -> dict:
    """The flattened configuration minus the keys that cannot change results (a DictConfig
    or the plain dict of a saved, resolved config.yaml)."""
    flat = {}

    def walk(node, prefix=""):
        for k, v in node.items():
            key = f"{prefix}{k}"
            if isinstance(v, dict):
                walk(v, key + ".")
            elif _is_identity(key):
                flat[key] = v

    walk(OmegaConf.to_container(cfg, resolve=True, enum_to_str=True) if isinstance(cfg, DictConfig) else cfg)
    return flat


def check_log_layout(run_dir: Path, cfg: DictConfig, keys) -> None:
    """A run that will write more rows keeps its logs' columns (a finished one writes none);
    ``keys``: those of SHAPES_LOGS that shape this run's logs."""
    saved = OmegaConf.load(run_dir / ".hydra" / "config.yaml")
    for key in keys:
        log = SHAPES_LOGS[key]
        was, now = OmegaConf.select(saved, key), OmegaConf.select(cfg, key)
        if was is not None and was != now:
            raise ConfigError(f"{run_dir} was made with {key}={str(was).lower()}, which decides the columns of its "
                              f"{log}; resume it with {key}={str(was).lower()}, or pass another hydra.run.dir for "
                              f"{key}={str(now).lower()}")


def check_foreign(run_dir: Path) -> None:
    """A directory without run.json may hold only Hydra's job log, and the .hydra/ and .lock
    (run_lock.py) of a start killed before its run.json was written."""
    if run_dir.is_dir():
        ours = (".hydra", ".lock")
        foreign = [p.name for p in run_dir.iterdir() if not p.name.endswith(".log") and p.name not in ours]
        if foreign:
            raise ConfigError(f"{run_dir} exists and is not a discor_platform run directory "
                              f"(holds {', '.join(sorted(foreign)[:3])}); pass another hydra.run.dir")


def save_hydra_files(run_dir: Path, cfg: DictConfig, hydra_cfg, overrides) -> None:
    out = run_dir / ".hydra"
    out.mkdir(parents=True, exist_ok=True)
    OmegaConf.save(cfg, out / "config.yaml", resolve=True)
    OmegaConf.save(OmegaConf.create(list(overrides)), out / "overrides.yaml")
    hydra = OmegaConf.to_container(hydra_cfg, resolve=False)
    hydra.get("job", {}).pop("env_set", None)  # user-set environment variables may be secrets
    OmegaConf.save(OmegaConf.create({"hydra": hydra}), out / "hydra.yaml")


def seed_list(cfg: DictConfig) -> List[int]:
    """The seeds of ``seeds=K`` (seed .. seed+K-1) or of ``seeds=[a, b, ...]``."""
    if isinstance(cfg.seeds, int):
        return [int(cfg.seed) + i for i in range(int(cfg.seeds))]
    return [int(s) for s in cfg.seeds]


def seed_dirs(cfg, hydra_cfg, seeds) -> List[Path]:
    """Each seed's single-run directory; under an explicit hydra.run.dir, <dir>/seed<s>."""
    choices, overrides = hydra_cfg.runtime.choices, list(hydra_cfg.overrides.task)
    out = Path(hydra_cfg.runtime.output_dir)
    if Path(run_dir_name(choices, overrides, cfg.seed, cfg.seeds)) == out:
        return [Path(run_dir_name(choices, overrides, s)) for s in seeds]
    return [out / f"seed{s}" for s in seeds]
