"""The configuration's history, in one place: keys renamed, added and removed since runs were
made, and the two things done with it. A run directory made under older keys resumes under
today's (``check_same_config``), and a record's .hydra files are brought up to today's keys so
that each run re-runs from its recorded overrides (``migrate``)."""
from __future__ import annotations

import dataclasses
import re
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from discor_platform.config.errors import ConfigError
from discor_platform.config.schema import ALGO_SCHEMAS, WEIGHTING_SCHEMAS
from discor_platform.rundir import RESUMES_ELSEWHERE, identity, run_dir_name
from discor_platform.storage import replace_atomically

# Keys an algorithm renamed: algo name -> {old key: its name now}. The old name is refused on the
# command line, naming the new one. tau is DisCor's temperature alone (SAC's Polyak rate was
# ``tau``); DQN's and FQI's entropy weight alpha was ``soft_temperature``.
RENAMED = {"sac": {"tau": "target_update_rate"}, "dqn": {"soft_temperature": "alpha"},
           "fqi": {"soft_temperature": "alpha"}}


def _tau_rule_ran(saved: dict) -> str:
    """Before tau_rule, tabular DisCor (exact mode, the sampled oracle) took tau from the mean
    of its exponent's argument unless tau was fixed; online DisCor always moved it as the paper."""
    tabular = saved.get("trainer.source") == "exact" or saved.get("algo.weighting.name") == "discor_oracle"
    return "mean_exponent" if tabular and not saved.get("algo.weighting.fixed_tau") else "moving_average"


# Keys added after runs were made without them: a saved config without one ran as this value
# does (a function of the saved flat config where that depends on it), so it may resume under it.
ADDED_LATER = {"precision": "fp32", "compile": False, "replay_device": "auto", "algo.weighting.exact_base": "uniform",
               "algo.weighting.next_actions": "independent", "algo.weighting.delta_init": "zero",
               "algo.weighting.tau_rule": _tau_rule_ran}
# ADDED_LATER keys whose default changed since runs were made without them: migrate writes the
# override that selects the value they ran as.
CHANGED_DEFAULTS = ("algo.weighting.tau_rule",)
# Keys dropped from a schema where they never had an effect (exact FQI fits every (s, a) and
# keeps no replay): a saved config that has one resumes without it.
REMOVED_LATER = ("algo.batch_size", "algo.replay_size", "algo.n_step", "algo.task_balanced", "algo.frame_slack")


def renamed_of(schema) -> dict:
    """The keys a schema renamed (old -> new): an algorithm's own, none for other nodes."""
    return next((RENAMED.get(name, {}) for name, cls in ALGO_SCHEMAS.items() if cls is schema), {})


def renamed_keys() -> dict:
    """Every renamed key as a flat key of the whole config: old -> new."""
    return {f"algo.{old}": f"algo.{new}" for keys in RENAMED.values() for old, new in keys.items()}


def ran_as(key: str, saved: dict):
    """The value an ADDED_LATER key had in a run whose flat config ``saved`` lacks it."""
    value = ADDED_LATER[key]
    return value(saved) if callable(value) else value


def as_today(saved: dict, now: dict) -> dict:
    """A saved flat config in today's keys, for the keys of ``now`` (a flat config of today):
    renamed keys under their new names, added keys at the value the run ran as, removed ones gone."""
    renamed = renamed_keys()
    saved = {renamed.get(k, k) if renamed.get(k) in now else k: v for k, v in saved.items()}  # same knob, new name
    saved = {**{k: ran_as(k, saved) for k in ADDED_LATER if k in now}, **saved}  # keys this configuration has
    return {k: v for k, v in saved.items() if k in now or k not in REMOVED_LATER}


def check_same_config(run_dir: Path, cfg: DictConfig) -> None:
    """``cfg`` may resume ``run_dir`` only if the run's saved config, in today's keys, is the same."""
    saved_path = run_dir / ".hydra" / "config.yaml"
    if not saved_path.exists():
        raise ConfigError(f"{run_dir} has a run.json but no .hydra/config.yaml; it is damaged, refusing to resume")
    saved, now = identity(OmegaConf.load(saved_path)), identity(cfg)
    for key in RESUMES_ELSEWHERE:
        saved.pop(key, None)
        now.pop(key, None)
    saved = as_today(saved, now)
    diff = [f"{k}: {saved.get(k, '<absent>')!r} -> {now.get(k, '<absent>')!r}"
            for k in sorted(set(saved) | set(now)) if saved.get(k) != now.get(k)]
    if diff:
        raise ConfigError(f"run directory {run_dir} was made by a different configuration "
                          f"({'; '.join(diff[:3])}{'; ...' if len(diff) > 3 else ''}); "
                          f"pass another hydra.run.dir or remove that directory")


# ---- migrate: a record's .hydra files in today's keys --------------------------------------
# A renamed key takes its new name in all three files; config.yaml drops the removed keys. A
# CHANGED_DEFAULTS key is written with the value the run ran as; where that is no longer the
# default (tabular DisCor's tau_rule: mean_exponent before the paper's moving average became it),
# the override that selects it is added too and the run moves to the directory its overrides now
# name, so re-running them finds it. Values, run.json and the logs are left as they are.

def _config(text: str, schema, renamed: dict) -> str:
    cfg = OmegaConf.to_container(OmegaConf.create(text))
    fields = {f.name for f in dataclasses.fields(schema)}
    algo = {}
    for key, value in cfg["algo"].items():
        key = renamed.get(key, key)
        if key in fields or f"algo.{key}" not in REMOVED_LATER:
            algo[key] = value
    cfg["algo"] = algo
    return OmegaConf.to_yaml(OmegaConf.create(cfg))


def _overrides(text: str, schema, renamed: dict) -> str:
    """``algo.<old>`` as an override (``=``) or a sweep parameter (``:``), with any + or ~."""
    for old, new in renamed.items():
        text = re.sub(rf"(?<![\w.])algo\.{old}(?=[=:])", f"algo.{new}", text)
    return text


def _added_keys(run: Path) -> Path:
    """Write each CHANGED_DEFAULTS key a run's config.yaml lacks with the value it ran as; where
    that is not today's default, add its override and move the run to the directory those
    overrides name. The run's (possibly new) location."""
    hydra = run / ".hydra"
    cfg = OmegaConf.to_container(OmegaConf.load(hydra / "config.yaml"))
    flat = identity(cfg)
    for key in CHANGED_DEFAULTS:
        *parents, leaf = key.split(".")
        node = cfg
        for part in parents:
            node = node.get(part) if isinstance(node, dict) else None
        schema = WEIGHTING_SCHEMAS.get(str(node.get("name"))) if isinstance(node, dict) else None
        if schema is None or leaf in node or leaf not in {f.name for f in dataclasses.fields(schema)}:
            continue
        value = ran_as(key, flat)
        node[leaf] = value
        writes = {"config.yaml": OmegaConf.to_yaml(OmegaConf.create(cfg))}
        target = run
        if value != str(getattr(schema, leaf)):  # computed whole before anything is written
            override = f"{key}={value}"
            overrides = OmegaConf.to_container(OmegaConf.load(hydra / "overrides.yaml")) + [override]
            saved = OmegaConf.load(hydra / "hydra.yaml")
            saved.hydra.overrides.task = list(saved.hydra.overrides.task) + [override]
            # the run's own naming: every run migrate adds a key to predates named tasks, games and ids
            name = Path(run_dir_name(saved.hydra.runtime.choices, overrides, cfg["seed"], cfg.get("seeds", 0),
                                     named_env=False))
            saved.hydra.runtime.output_dir = str(Path(saved.hydra.runtime.output_dir).parent.parent
                                                 / name.parent.name / run.name)
            writes.update({"overrides.yaml": OmegaConf.to_yaml(OmegaConf.create(overrides)),
                           "hydra.yaml": OmegaConf.to_yaml(saved)})
            target = run.parent.parent / name.parent.name / run.name
            if target != run and target.exists():
                raise FileExistsError(f"{run} would move to {target}, which exists; migrate before adding new runs")
        for name_, text in writes.items():
            replace_atomically(hydra / name_, text.encode())
        if target != run:
            target.parent.mkdir(parents=True, exist_ok=True)
            run.rename(target)
            if not any(run.parent.iterdir()):
                run.parent.rmdir()
            run, hydra = target, target / ".hydra"
    return run


def migrate(dest: Path) -> int:
    """Migrate every run below ``dest`` in place; the number of runs whose files changed."""
    from discor_platform.analysis.collect import find_run_dirs

    n = 0
    for run in find_run_dirs([dest]):
        config = run / ".hydra" / "config.yaml"
        if not config.is_file():
            continue
        name = OmegaConf.load(config).get("algo", {}).get("name")
        schema = ALGO_SCHEMAS.get(name)
        if schema is None:
            continue
        changed = False
        for file, rewrite in (("config.yaml", _config), ("overrides.yaml", _overrides), ("hydra.yaml", _overrides)):
            path = run / ".hydra" / file
            if path.is_file():
                old = path.read_text()
                new = rewrite(old, schema, RENAMED.get(name, {}))
                if new != old:
                    replace_atomically(path, new.encode())
                    changed = True
        before = config.read_bytes()
        moved = _added_keys(run)  # after the renames: the directory today's overrides name
        changed = changed or moved != run or before != (moved / ".hydra" / "config.yaml").read_bytes()
        n += changed
    return n
