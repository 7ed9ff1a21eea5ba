"""``python -m discor_platform [overrides]``: compose, validate, build, run."""
from __future__ import annotations

import os
import signal
import sys
from pathlib import Path

import hydra
from omegaconf import DictConfig


def config_dir() -> str:
    here = Path(__file__).resolve().parent
    shipped = here / "conf"              # a regular install: conf/ shipped as package data
    return str(shipped if (shipped / "config.yaml").exists() else here.parent / "conf")


# Hydra's flags that print instead of running, or that choose another config tree: no pre-check.
_NO_PRECHECK = ("cfg", "info", "hydra_help", "shell_completion", "config_path", "config_name", "config_dir")


def _fail(message: str) -> None:
    print(f"discor_platform: error: {message}", file=sys.stderr)
    sys.exit(2)


@hydra.main(version_base="1.3", config_path=config_dir(), config_name="config")
def _job(cfg: DictConfig) -> None:
    from hydra.core.hydra_config import HydraConfig

    from discor_platform import sweep_parent
    from discor_platform.config.errors import ConfigError
    from discor_platform.run import run
    from discor_platform.storage import StorageError
    from hydra.types import RunMode

    from discor_platform.loop import RunDiverged, RunInterrupted

    try:
        run(cfg, HydraConfig.get())
    except ConfigError as err:
        _fail(str(err))
    except StorageError as err:
        print(f"discor_platform: error: {err}; free space (or fix the folder) and re-run the same command "
              "to resume from the last checkpoint", file=sys.stderr)
        sys.exit(1)
    except RunDiverged:  # said and recorded (lifecycle.record_outcome); a sweep goes on to its next run
        if HydraConfig.get().mode != RunMode.MULTIRUN:
            sys.exit(1)
    except RunInterrupted as stop:
        # Under submitit the previous handler requeues the job (SIGUSR2) or logs (SIGTERM);
        # the checkpoint is on disk, so the requeued job resumes exactly.
        if callable(stop.previous_handler) and stop.previous_handler is not signal.default_int_handler:
            stop.previous_handler(stop.signum, None)
        if sweep_parent.orphaned():  # a worker of a sweep that is gone: no one will send it more work
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(128 + stop.signum)
        sys.exit(128 + stop.signum)


def _register_slurm_launcher() -> None:
    """Our SLURM launcher (runs_per_job) registered by hand: Hydra's plugin scan does not see
    an editable install's part of the hydra_plugins namespace (it does see a wheel's)."""
    import importlib.util

    if importlib.util.find_spec("hydra_plugins.hydra_submitit_launcher") is None:
        return  # the slurm extra is not installed; hydra/launcher=slurm then says so
    from hydra.core.plugins import Plugins

    from hydra_plugins.discor_platform_launcher.packed_slurm import PackedSlurmLauncher

    Plugins.instance().register(PackedSlurmLauncher)


def _flags_first(argv, overrides):
    rest = list(argv)
    for override in overrides:
        rest.remove(override)
    return rest + list(overrides)


def main() -> None:
    from discor_platform.config.groups import print_help
    from discor_platform.config.precheck import precheck
    from discor_platform.config.schema import register
    from discor_platform.config.errors import ConfigError
    from discor_platform.rundir import register_resolver

    register()
    register_resolver()
    _register_slurm_launcher()
    from hydra._internal.utils import get_args_parser

    # Hydra's own parser (its flags, its errors), taking flags between overrides too
    # (`... algo=sac -m seed=0,1`), which Hydra's parse inside _job below does not: flags first.
    args = get_args_parser().parse_intermixed_args(sys.argv[1:])
    sys.argv[1:] = _flags_first(sys.argv[1:], args.overrides)
    if args.help:
        print_help(config_dir())
        return
    if not any(getattr(args, flag) for flag in _NO_PRECHECK):
        try:
            jobs = precheck(args.overrides, config_dir(), multirun=args.multirun)
        except ConfigError as err:
            _fail(str(err))
        if jobs:
            from discor_platform.progress import announce_sweep

            announce_sweep(jobs)
    _job()


if __name__ == "__main__":
    main()
