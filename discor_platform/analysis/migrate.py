"""Bring a record's .hydra files up to today's config keys, so each run re-runs from its
recorded overrides: a key its algorithm's schema renamed since (``renamed``, e.g. SAC's
``tau`` -> ``target_update_rate``, DQN's and FQI's ``soft_temperature`` -> ``alpha``) takes its
new name, and config.yaml drops the keys the schema removed because they never had an effect
there (rundir.REMOVED_LATER). Values, run.json and the logs are left as they are."""
from __future__ import annotations

import dataclasses
import re
from pathlib import Path

from omegaconf import OmegaConf

from discor_platform.analysis.collect import find_run_dirs
from discor_platform.config.schema import ALGO_SCHEMAS
from discor_platform.rundir import REMOVED_LATER
from discor_platform.storage import replace_atomically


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
        n += changed
    return n
