"""Validate the command line before Hydra creates anything: compose every configuration
a command asks for and check it, so a bad input costs no compute and overwrites nothing."""
from __future__ import annotations

import copy
import dataclasses
import importlib.util
import itertools
import os
import re
import sys
from collections import OrderedDict
from pathlib import Path
from typing import List

import numpy as np

from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from hydra.types import RunMode
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.errors import ConfigCompositionException, MissingConfigException, OverrideParseException
from omegaconf import OmegaConf, open_dict, read_write
from omegaconf.errors import ConfigAttributeError, ConfigKeyError, OmegaConfBaseException, ValidationError

from discor_platform.config.errors import ConfigError, suggest, unknown_key
from discor_platform.config.groups import search_paths, group_options, is_user_group
from discor_platform.config.history import renamed_of
from discor_platform.config.memory import check_memory
from discor_platform.config.slurm_check import check_slurm_devices, is_slurm, slurm_launcher_chosen
from discor_platform.config.validate import validate
from discor_platform.device import check_in_job
from discor_platform.envs import check_action_space


def _one_line(err: Exception) -> str:
    cause = err.__cause__ or err.__context__
    if "protocol/tabular" in str(err) and isinstance(cause, (ConfigKeyError, ConfigAttributeError)):
        # The tabular protocol sets DQN/FQI keys; only a discrete-action algorithm has them.
        return (f"the tabular MDPs have discrete actions and their protocol sets {cause.full_key}, which this "
                "algorithm does not have; valid choices: algo=dqn|per_dqn|discor_dqn (sampled mode) or "
                "mode=exact (exact FQI)")
    if isinstance(cause, (ConfigKeyError, ConfigAttributeError)) and dataclasses.is_dataclass(cause.object_type):
        fields = [f.name for f in dataclasses.fields(cause.object_type)]
        return unknown_key(cause.full_key, fields, renamed=renamed_of(cause.object_type))
    choice = re.match(r"Invalid value '(.*)', expected one of \[(.*)\]", str(cause).splitlines()[0]) if cause else None
    if isinstance(cause, ValidationError) and choice:  # an Enum field (config/choices.py)
        value, options = choice.group(1), choice.group(2).split(", ")
        return f"{cause.full_key}={value!r} is not valid{suggest(value, options)}; valid choices: {', '.join(options)}"
    if isinstance(cause, OmegaConfBaseException):
        key = cause.full_key  # set (or None) on every OmegaConf error
        first = str(cause).splitlines()[0]
        return f"bad value for '{key}': {first}" if key else first
    lines = [ln.strip() for ln in str(err).splitlines() if ln.strip()]
    return "; ".join(lines[:2])


# Groups with no default in config.yaml: a choice is appended to the defaults list.
APPENDED_GROUPS = ("debug", "variant")


# Hydra's own groups a user picks from (its plugins add options): a typo there is a traceback.
HYDRA_GROUPS = ("hydra/launcher", "hydra/sweeper", "hydra/job_logging", "hydra/hydra_logging")


def _require_options(key: str, values, options, null_ok: bool = True) -> None:
    for v in values:
        if v not in options and not (null_ok and v == "null"):
            raise ConfigError(f"unknown {key} '{v}'{suggest(v, options)}; valid choices: {', '.join(options)}")


def _check_groups(parsed, search=()) -> None:
    for ov in parsed:
        key = ov.get_key_element().lstrip("+~")
        if ov.is_delete() or not is_user_group(key):
            continue
        if key in APPENDED_GROUPS and not ov.get_key_element().startswith("+"):
            raise ConfigError(f"{key} is appended to the defaults, write +{ov.input_line} "
                              f"(valid choices: {', '.join(group_options(key, search))})")
        options = group_options(key, search)
        values = list(ov.sweep_string_iterator()) if ov.is_sweep_override() else [ov.get_value_element_as_str()]
        _require_options(key, values, options)


def sweep_lists(parsed) -> "OrderedDict[str, List[str]]":
    """Each key's values, as Hydra's BasicSweeper lists them (a preset's hydra.sweeper.params
    first, then the command line; the later of one key wins): their product is the jobs.
    A glob or other sweep that only Hydra can expand is left to each job's own check."""
    lists: "OrderedDict[str, List[str]]" = OrderedDict()
    for ov in parsed:
        key = ov.get_key_element()
        if ov.is_sweep_override():
            try:
                lists[key] = [f"{key}={v}" for v in ov.sweep_string_iterator()]
            except Exception:  # noqa: BLE001 (glob and other sweeps Hydra expands itself)
                lists.pop(key, None)
        else:
            lists[key] = [ov.input_line]
    return lists


class _Jobs:
    """Every job of a command, composed once per choice of config groups (and of the values
    that cannot be laid on a composed config); swept values are then set on a copy, as Hydra
    sets a value override after composing (OmegaConf.update, merge)."""

    def __init__(self, lists, searchpath: List[str]):
        self.lists, self.searchpath = lists, searchpath
        self.swept = {k for k, v in lists.items() if len(v) > 1 and self._overlaid(k, v) and not self._touched(k)}
        self._composed, self._values = {}, {}

    def _touched(self, key: str) -> bool:
        """Another override sets this key, a node above it or one below it (``++seed=5``,
        ``x={...}``, ``~x.y``): Hydra applies them in order, so this one cannot be laid on last."""
        def bare(k):
            return k.lstrip("+~")
        values = [o for o in self.lists if not is_user_group(bare(o))]  # a group's choice is made before values
        return any(other != key and (bare(other) == key or key.startswith(bare(other) + ".")
                                     or bare(other).startswith(key + "."))
                   for other in values)

    @staticmethod
    def _overlaid(key: str, values: List[str]) -> bool:
        if key.startswith(("+", "~", "hydra")) or is_user_group(key.lstrip("+~")):
            return False
        parsed = _parser().parse_overrides(values)
        return all(not isinstance(ov.value(), dict) for ov in parsed)

    def __len__(self) -> int:
        return int(np.prod([len(v) for v in self.lists.values()])) if self.lists else 1

    def __iter__(self):
        for job in itertools.product(*self.lists.values()):
            yield list(job), self.compose(list(job))

    def _base(self, job: List[str]) -> tuple:
        return tuple(o for k, o in zip(self.lists, job) if k not in self.swept)

    def seed(self, job: List[str], composed) -> None:
        """``composed``: the job composed with Hydra's node (compose's return_hydra_config),
        which compose without it drops the same way. Its swept values are set again per job."""
        cfg = copy.deepcopy(composed)
        with read_write(cfg), open_dict(cfg):
            del cfg["hydra"]
        self._composed[self._base(job)] = cfg

    def compose(self, job: List[str]):
        keys = list(self.lists)
        base = self._base(job)
        if base not in self._composed:
            self._composed[base] = _compose(self.searchpath + list(base))
        cfg = copy.deepcopy(self._composed[base])
        for key, override in zip(keys, job):
            if key in self.swept:
                if override not in self._values:
                    self._values[override] = _parser().parse_overrides([override])[0].value()
                try:
                    OmegaConf.update(cfg, key, self._values[override], merge=True)
                except OmegaConfBaseException:  # Hydra's own message for the bad value
                    return _compose(self.searchpath + job)
        return cfg


def _master_config(overrides: List[str]):
    """The configuration Hydra's sweeper is set up with (its hydra.mode and sweeper params):
    composed in MULTIRUN mode, which skips every swept override."""
    loader = GlobalHydra.instance().config_loader()
    try:
        return loader.load_configuration("config", overrides, run_mode=RunMode.MULTIRUN)
    except (ConfigCompositionException, MissingConfigException, ValidationError, ConfigKeyError) as err:
        raise ConfigError(_one_line(err)) from None


def _parser():
    """Hydra's override parser with the config loader, so glob() sweeps of groups expand."""
    return OverridesParser.create(config_loader=GlobalHydra.instance().config_loader())


def _compose(overrides: List[str]):
    try:
        return compose("config", overrides=overrides)
    except (ConfigCompositionException, MissingConfigException, ValidationError, ConfigKeyError) as err:
        raise ConfigError(_one_line(err)) from None


# A sweep with more jobs than this says that it is checking them (~15 ms a job, 0.25 s a composition).
_SAY_CHECKING = 100


def _check_hydra_overrides(overrides: List[str], config_dir: str) -> None:
    """The Hydra settings a user passes that fail inside Hydra with a traceback: a SLURM
    launcher without its extra, a run directory that cannot be made."""
    for o in overrides:
        key, _, value = o.lstrip("+~").partition("=")
        if key in HYDRA_GROUPS:
            _require_options(key, value.split(","), group_options(key), null_ok=False)
        if key == "hydra/launcher":
            if (is_slurm(value, config_dir)
                    and importlib.util.find_spec("hydra_plugins.hydra_submitit_launcher") is None):
                raise ConfigError(f"hydra/launcher={value} needs the slurm extra, which is not installed: "
                                  'pip install -e ".[slurm]"')
        elif key in ("hydra.run.dir", "hydra.sweep.dir") and value:
            why = unwritable(Path(value))
            if why:
                raise ConfigError(f"{key}={value}: {why}; pass a folder this user can write")


def unwritable(path: Path) -> str | None:
    """Why a directory cannot be made at ``path`` (None: it can), without writing anything."""
    path = Path(os.path.abspath(path))
    if path.exists() and not path.is_dir():
        return "it is a file, not a folder"
    if str(path).startswith(("/proc/", "/sys/")) or str(path) in ("/proc", "/sys"):
        return "it is under a kernel file system (/proc or /sys)"
    parent = path
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        return f"{parent} is a file, not a folder"
    if os.statvfs(parent).f_flag & os.ST_RDONLY:
        return f"{parent} is on a read-only file system"
    if not os.access(parent, os.W_OK | os.X_OK):
        return f"{parent} is not writable by this user"
    return None


def precheck(overrides: List[str], config_dir: str, multirun: bool = False) -> int:
    """``overrides``: the command line's overrides, as Hydra's argument parser returns them;
    ``multirun``: its -m flag. Returns the number of jobs of a sweep (0 for a single run)."""
    hydra_overrides = [o for o in overrides if o.lstrip("+~").startswith("hydra")]
    task_overrides = [o for o in overrides if o not in hydra_overrides]
    searchpath = [o for o in hydra_overrides if o.lstrip("+~").startswith("hydra.searchpath=")]
    slurm = slurm_launcher_chosen(hydra_overrides, config_dir)
    with initialize_config_dir(config_dir=config_dir, version_base="1.3"):
        _check_hydra_overrides(hydra_overrides, config_dir)
        try:
            parsed = _parser().parse_overrides(task_overrides)
        except OverrideParseException as err:
            raise ConfigError(f"cannot parse overrides: {str(err).splitlines()[0]}") from None
        _check_groups(parsed, search_paths(searchpath))
        mode = [o for o in overrides if o.lstrip("+~").startswith(("hydra.mode=", "hydra.sweeper."))]
        # The preset's own sweep (hydra.sweeper.params) joins the command line's in a multirun,
        # read as Hydra reads it: from the configuration composed without the swept overrides.
        run_cfg = _master_config(searchpath + task_overrides + mode)
        multirun = multirun or run_cfg.hydra.mode == RunMode.MULTIRUN
        params = [f"{k}={v}" for k, v in (run_cfg.hydra.sweeper.get("params") or {}).items()] if multirun else []
        try:
            preset = _parser().parse_overrides(params)
        except OverrideParseException as err:
            raise ConfigError(f"cannot parse the preset's hydra.sweeper.params: {str(err).splitlines()[0]}") from None
        lists = sweep_lists(preset + parsed)
        jobs = _Jobs(lists, searchpath)
        if not any(ov.is_sweep_override() for ov in preset + parsed):  # one job, the master config (composed once)
            jobs.seed([values[0] for values in lists.values()], run_cfg)
        if len(jobs) > _SAY_CHECKING:
            print(f"discor_platform: checking the {len(jobs)} jobs of this sweep before the first starts",
                  file=sys.stderr, flush=True)
        devices, checked_envs = set(), set()
        for i, (job, cfg) in enumerate(jobs):
            validate(cfg)
            if not slurm:  # a SLURM job's node checks its own memory (run.py)
                check_memory(cfg, "cpu" if str(cfg.device) == "cpu" else "cuda")
            env_kind = (cfg.env.suite, cfg.env.get("id"), cfg.env.action_type)
            if env_kind not in checked_envs:  # one env built per gymnasium id, not per combination
                check_action_space(cfg.env)
                checked_envs.add(env_kind)
            devices.add(str(cfg.device))
            if i == 0 and OmegaConf.is_list(cfg.seeds) and multirun:
                _check_seed_sweep(lists)
            if i == 0 and slurm:  # the launcher's settings are the same for every combination
                launcher = compose("config", overrides=searchpath + job + hydra_overrides,
                                   return_hydra_config=True).hydra.launcher
        if slurm:
            check_slurm_devices(devices, launcher)
        else:  # the jobs run on this machine: its CUDA decides, before Hydra writes anything
            for device in devices:
                check_in_job(device, False)
        counted = all(ov.get_key_element() in lists for ov in preset + parsed)  # no sweep left to Hydra
        return len(jobs) if multirun and counted else 0


def _check_seed_sweep(lists) -> None:
    """A list seeds=[...] names every seed its job trains, so a swept seed (on the command
    line, or in a preset's hydra.sweeper.params) would train each list once per seed value."""
    swept = lists.get("seed", [])
    if len(swept) > 1:
        values = ",".join(o.split("=", 1)[1] for o in swept)
        raise ConfigError(f"seed is swept ({values}) while seeds= lists the seeds each job trains, so every list "
                          f"would run once per seed; fix seed to one value (e.g. seed={values.split(',')[0]})")
