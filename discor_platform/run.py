"""One run: check the run directory, build the parts, hand them to the trainer; with
``seeds``, the fused group of run_seeds.py."""
from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

from discor_platform import run_lock, threads
from discor_platform.config.validate import validate
from discor_platform.lane import build_lane
from discor_platform.lifecycle import check_run_dir, open_run_dir, record_outcome
from discor_platform.logging.metadata import RunInfo
from discor_platform.run_seeds import run_seeds


def run(cfg: DictConfig, hydra_cfg) -> str:
    """Returns 'finished' or 'already finished'; raises ConfigError on bad input."""
    validate(cfg)  # also inside each job of a sweep: combinations the pre-check skipped
    if cfg.seeds:
        return run_seeds(cfg, hydra_cfg)
    run_dir = Path(hydra_cfg.runtime.output_dir)
    if check_run_dir(cfg, run_dir) is None:  # refused or finished: no lock file is written
        return "already finished"
    with run_lock.hold([run_dir]):
        info = check_run_dir(cfg, run_dir, say=False)  # again, now that no other process can change it
        if info is None:
            return "already finished"
        open_run_dir(cfg, hydra_cfg, run_dir, info, list(hydra_cfg.overrides.task))
        with record_outcome([info], [run_dir]):
            return _train(cfg, hydra_cfg, run_dir, info, dict(hydra_cfg.runtime.choices))


def _train(cfg: DictConfig, hydra_cfg, run_dir: Path, info: RunInfo, choices: dict) -> str:
    n_threads = threads.choose(cfg, hydra_cfg, info.data.get("torch_threads"))
    lane = build_lane(cfg, run_dir, info, choices, n_threads)
    lane.trainer.governor = threads.governor_for(cfg, hydra_cfg, n_threads, lane.trainer.agent)
    restored = lane.trainer.checkpointer.load_latest()
    lane.restore(restored)
    try:
        lane.trainer.run(resumed=restored is not None)
    finally:
        lane.close()
    lane.finished()
    return "finished"
