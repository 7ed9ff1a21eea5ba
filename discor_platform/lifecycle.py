"""A run directory's life around training: may this configuration run there (check), make
it a run directory (open), and record in run.json how training ended when it did not finish.
Between check and open the caller holds the directory's lock (run_lock.py) and checks again."""
from __future__ import annotations

import contextlib
import signal
import sys
import traceback
from pathlib import Path

from omegaconf import DictConfig

from discor_platform import rundir
from discor_platform.config import history
from discor_platform.logging.metadata import RunInfo, now
from discor_platform.run_contract import check_contract
from discor_platform.storage import StorageError, remove_quietly
from discor_platform.loop import RunDiverged, RunInterrupted


def check_run_dir(cfg: DictConfig, run_dir: Path, say: bool = True) -> RunInfo | None:
    """May ``cfg`` run in ``run_dir``? Its RunInfo, or None when the run already finished
    (said unless ``say`` is false). Writes nothing: a refusal leaves every directory as it was."""
    check_contract(run_dir)
    info = RunInfo(run_dir / "run.json")
    if info.data:
        history.check_same_config(run_dir, cfg)
        if info.data.get("status") == "finished":
            if say:
                print(f"discor_platform: run already finished, nothing to do: {run_dir}")
            return None
        if info.data.get("status") == "diverged":  # deterministic: it would diverge again
            if say:
                d = info.data.get("diverged", {})
                print(f"discor_platform: run diverged at step {d.get('step')} ({d.get('quantity')}), nothing to do "
                      f"(remove it to train it again): {run_dir}")
            return None
        rundir.check_log_layout(run_dir, cfg, log_layout_keys(cfg))
    else:
        rundir.check_foreign(run_dir)
    return info


def log_layout_keys(cfg: DictConfig) -> tuple:
    """The keys of rundir.SHAPES_LOGS that shape this run's logs: the Monte-Carlo check's
    columns exist for online, non-tabular, single-task runs only (lane.py)."""
    from discor_platform.envs import is_multi_task

    mc = cfg.trainer.source == "online" and cfg.env.suite != "tabular" and not is_multi_task(cfg.env)
    return ("trainer.mc_value_error",) if mc else ()


def open_run_dir(cfg: DictConfig, hydra_cfg, run_dir: Path, info: RunInfo, overrides) -> None:
    remove_quietly(run_dir / "run.json.tmp")  # left by an update that failed (a full disk)
    if not info.data:
        run_dir.mkdir(parents=True, exist_ok=True)
        rundir.save_hydra_files(run_dir, cfg, hydra_cfg, overrides)
    choices = dict(hydra_cfg.runtime.choices)
    choices["env"] = rundir.env_label(choices["env"], overrides)  # env=mt1 env.task=...: that task's runs
    info.start(cfg, choices)


@contextlib.contextmanager
def record_outcome(infos, run_dirs):
    """Record in each run.json how the runs ended when they did not finish."""
    try:
        yield
    except RunDiverged as diverged:
        for info, run_dir in zip(infos, run_dirs):
            if Path(run_dir) == Path(diverged.run_dir):
                info.update(status="diverged", diverged={"step": diverged.step, "quantity": diverged.quantity},
                            end_time=now())
            else:  # a seed trained beside it: stopped at its last checkpoint, resumable
                info.update(interrupted={"signal": None, "step": None, "time": now(),
                                         "reason": f"seed trained beside it diverged ({diverged.run_dir})"})
        print(f"discor_platform: {diverged}; the run is recorded as diverged: {diverged.run_dir}", file=sys.stderr)
        raise
    except RunInterrupted as stop:
        for info, run_dir in zip(infos, run_dirs):
            info.update(interrupted={"signal": signal.Signals(stop.signum).name, "step": stop.step, "time": now()})
            print(f"discor_platform: {stop}; checkpoint saved, re-run the same command to resume: {run_dir}",
                  file=sys.stderr)
        raise
    except BaseException as err:
        # A real failure (not a stop signal): recorded, and not retried by any launcher.
        if not isinstance(err, KeyboardInterrupt):
            for info in infos:
                try:
                    info.update(status="failed", error=f"{type(err).__name__}: {err}",
                                traceback=traceback.format_exc(limit=20), end_time=now())
                except StorageError:  # the disk that failed the run: run.json stays as it was, whole
                    pass
        raise
