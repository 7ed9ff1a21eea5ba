"""A run's training loop built in this process, without the CLI's run-directory bookkeeping:
for the tests and benchmarks that drive env and learning steps themselves (one seed's
Trainer, or K seeds fused as run.py fuses them)."""
from __future__ import annotations

from pathlib import Path
from typing import List, Tuple

from hydra import compose, initialize_config_dir
from omegaconf import DictConfig


def compose_run(overrides: List[str]) -> DictConfig:
    """The configuration the CLI would run for ``overrides``, validated."""
    from discor_platform.__main__ import config_dir
    from discor_platform.config.schema import register
    from discor_platform.config.validate import validate

    register()
    with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
        cfg = compose("config", overrides=list(overrides))
    validate(cfg)
    return cfg


def build_loop(cfg: DictConfig, root: Path, seeds: int = 0, threads: int = 1) -> Tuple[object, list]:
    """(loop, lanes): the online loop of seed cfg.seed, or with ``seeds`` = K > 0 of seeds cfg.seed ..
    cfg.seed + K - 1 fused (online_loop.py), each writing under root/<seed>. Close the lanes after."""
    from discor_platform.lane import build_lane
    from discor_platform.logging.metadata import RunInfo
    from discor_platform.online_loop import OnlineLoop

    lanes = []
    for k in range(max(seeds, 1)):
        one = cfg.copy()
        one.seed, one.seeds = int(cfg.seed) + k, 0
        run_dir = Path(root) / str(one.seed)
        run_dir.mkdir(parents=True)
        lanes.append(build_lane(one, run_dir, RunInfo(run_dir / "run.json"), {}, threads))
    if cfg.trainer.source == "exact":  # exact mode's own loop, one seed
        return lanes[0].trainer, lanes
    loop = OnlineLoop([lane.trainer for lane in lanes], fused=bool(seeds))
    return loop, lanes
