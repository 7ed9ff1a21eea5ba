"""Bring a record's .hydra files up to today's config keys, so each run re-runs from its
recorded overrides: a key its algorithm's schema renamed since (``renamed``, e.g. SAC's
``tau`` -> ``target_update_rate``, DQN's and FQI's ``soft_temperature`` -> ``alpha``) takes its
new name, and config.yaml drops the keys the schema removed because they never had an effect
there (rundir.REMOVED_LATER). A key added since (rundir.ADDED_LATER) is written with the value
the run ran as; where that is no longer the default (tabular DisCor's tau_rule: mean_exponent
before the paper's moving average became it), the override that selects it is added too and the
run moves to the directory its overrides now name, so re-running them finds it. Values, run.json
and the logs are left as they are."""
from __future__ import annotations

import dataclasses
import re
from pathlib import Path

from omegaconf import OmegaConf

from discor_platform.analysis.collect import find_run_dirs
from discor_platform.config.schema import ALGO_SCHEMAS
from discor_platform.config.weighting_schema import WEIGHTING_SCHEMAS
from discor_platform.rundir import REMOVED_LATER, identity, ran_as, run_dir_name
from discor_platform.storage import replace_atomically

# ADDED_LATER keys whose default changed since runs were made without them
CHANGED_DEFAULTS = ("algo.weighting.tau_rule",)


def _config(text: str, schema) -> str:
    cfg = OmegaConf.to_container(OmegaConf.create(text))
    fields = {f.name for f in dataclasses.fields(schema)}
    algo = {}
    for key, value in cfg["algo"].items():
        key = schema.renamed.get(key, key)
        if key in fields or f"algo.{key}" not in REMOVED_LATER:
            algo[key] = value
    cfg["algo"] = algo
    return OmegaConf.to_yaml(OmegaConf.create(cfg))


def _overrides(text: str, schema) -> str:
    """``algo.<old>`` as an override (``=``) or a sweep parameter (``:``), with any + or ~."""
    for old, new in schema.renamed.items():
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
    n = 0
    for run in find_run_dirs([dest]):
        config = run / ".hydra" / "config.yaml"
        if not config.is_file():
            continue
        schema = ALGO_SCHEMAS.get(OmegaConf.load(config).get("algo", {}).get("name"))
        if schema is None:
            continue
        changed = False
        for name, rewrite in (("config.yaml", _config), ("overrides.yaml", _overrides), ("hydra.yaml", _overrides)):
            path = run / ".hydra" / name
            if path.is_file():
                old = path.read_text()
                new = rewrite(old, schema)
                if new != old:
                    replace_atomically(path, new.encode())
                    changed = True
        before = config.read_bytes()
        moved = _added_keys(run)  # after the renames: the directory today's overrides name
        changed = changed or moved != run or before != (moved / ".hydra" / "config.yaml").read_bytes()
        n += changed
    return n
