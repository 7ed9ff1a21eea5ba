"""The one launcher of training: a list of run directories, one per seed. A single run is the
K = 1 case; ``seeds=K`` or ``seeds=[a,b,...]`` trains K seeds of one configuration in one
process with their networks fused (online_loop.py), and each seed writes the directory a
single run of that seed writes (the same path, config, logs and checkpoints), so the results
pipeline, resume and a later single-seed command all see ordinary runs.
check every directory (reads only) -> lock them -> check again -> open -> train -> record."""
from __future__ import annotations

import sys
from pathlib import Path
from typing import List

from hydra.types import RunMode
from omegaconf import DictConfig

from discor_platform import run_lock, rundir, threads
from discor_platform.checkpoint import Checkpointer
from discor_platform.config.errors import ConfigError
from discor_platform.config.validate import validate
from discor_platform.config.memory import check_memory
from discor_platform.device import check_in_job, resolve
from discor_platform.envs import check_action_space
from discor_platform.lane import build_lane
from discor_platform.progress import say_sweep_job
from discor_platform.lifecycle import check_run_dir, open_run_dir, record_outcome
from discor_platform.online_loop import OnlineLoop
from discor_platform.rundir import seed_dirs, seed_list


def run(cfg: DictConfig, hydra_cfg) -> str:
    """Returns 'finished' or 'already finished'; raises ConfigError on bad input."""
    validate(cfg)  # also inside each job of a sweep: combinations the pre-check skipped
    if hydra_cfg.mode == RunMode.MULTIRUN:
        say_sweep_job(int(hydra_cfg.job.num))
    check_in_job(str(cfg.device), bool(cfg.deterministic))
    check_action_space(cfg.env)  # before a run directory is written
    warn_if_nothing_learns(cfg)
    runs = _runs(cfg, hydra_cfg)
    plan = _plan(runs)  # refusals and finished runs leave no lock file
    if plan is None:
        return "already finished"
    check_memory_here(cfg, len(plan[0]))  # the seeds left to train, before any is opened
    with run_lock.hold([d for _, d, _ in plan[0]]):
        plan = _plan(runs, say=False)  # again, now that no other process can change them
        if plan is None:
            return "already finished"
        return _train(cfg, hydra_cfg, *plan)


def warn_if_nothing_learns(cfg: DictConfig) -> None:
    """A run of uniform-random actions only may be meant (a baseline), so it is said, not refused."""
    t = cfg.trainer
    if t.source != "online":
        return
    why = (f"trainer.warmup_steps={t.warmup_steps} >= trainer.total_steps={t.total_steps}"
           if t.warmup_steps >= t.total_steps else "trainer.updates_per_step=0" if t.updates_per_step == 0 else None)
    if why:
        print(f"discor_platform: warning: {why}: no learning step will happen and the policy stays the initial one "
              "(lower trainer.warmup_steps, or raise trainer.total_steps)", file=sys.stderr, flush=True)


def check_memory_here(cfg: DictConfig, seeds: int) -> None:
    """The memory check on the node that trains (a SLURM job's node, not the login node)."""
    import torch

    device = resolve(str(cfg.device))
    gpu = torch.cuda.get_device_properties(device).total_memory if device.type == "cuda" else None
    check_memory(cfg, device.type, gpu, seeds)


def _runs(cfg: DictConfig, hydra_cfg):
    """(configuration, run directory) of each seed: Hydra's output directory for one run."""
    if not cfg.seeds:
        return [(cfg, Path(hydra_cfg.runtime.output_dir))]
    seeds = seed_list(cfg)
    return list(zip((_seed_cfg(cfg, s) for s in seeds), seed_dirs(cfg, hydra_cfg, seeds)))


def _seed_cfg(cfg: DictConfig, seed: int) -> DictConfig:
    """The configuration a single run of ``seed`` has."""
    one = cfg.copy()
    one.seed, one.seeds = seed, 0
    return one


def _seed_overrides(overrides, seed: int) -> List[str]:
    return rundir.without_seed(overrides) + [f"seed={seed}"]


def _plan(runs, say: bool = True):
    """(the runs still to train as (cfg, dir, RunInfo), their common checkpoint steps), or
    None when every run has finished. Reads only: every check before any write."""
    checked = [(c, d, check_run_dir(c, d, say)) for c, d in runs]
    todo = [(c, d, info) for c, d, info in checked if info is not None]
    if not todo:
        return None
    return todo, _common_checkpoints([(c.seed, Checkpointer(d / "checkpoints", c.trainer.keep_checkpoints))
                                      for c, d, _ in todo])


def _common_checkpoints(todo) -> set | None:
    """The checkpoint steps every seed has (None: no seed has one); a mixture refuses."""
    steps = {seed: set(ckpt.steps()) for seed, ckpt in todo}
    if not any(steps.values()):
        return None
    common = set.intersection(*steps.values())
    if not common:
        at = ", ".join(f"seed {s}: {max(v) if v else 'none'}" for s, v in steps.items())
        raise ConfigError(f"the seeds' checkpoints are at different steps ({at}), so they cannot resume together; "
                          "resume each with seed=<n> (no seeds=), or pass the seeds that share a step")
    return common


def _train(cfg: DictConfig, hydra_cfg, todo, common) -> str:
    fused = bool(cfg.seeds)  # even when one seed of the group is left: the group's code path
    overrides = list(hydra_cfg.overrides.task)
    for c, d, info in todo:
        open_run_dir(c, hydra_cfg, d, info, _seed_overrides(overrides, c.seed) if fused else overrides)
    choices = dict(hydra_cfg.runtime.choices)
    choices["env"] = rundir.env_label(choices["env"], overrides)  # the wandb run's name, as run.json's
    with record_outcome([info for _, _, info in todo], [d for _, d, _ in todo]):
        # resumed runs keep the threads they started with (threads.choose), if they agree
        previous = {info.data.get("torch_threads") for _, _, info in todo}
        n_threads = threads.choose(cfg, hydra_cfg, previous.pop() if len(previous) == 1 else None)
        lanes = [build_lane(c, d, info, choices, n_threads, wandb_reinit="create_new" if fused else None)
                 for c, d, info in todo]
        agent = lanes[0].trainer.agent  # the governor reads the kind of network
        # online: one seed or K, through the one online loop; exact mode: one seed's ExactFQI
        online = cfg.trainer.source == "online"
        loop = OnlineLoop([lane.trainer for lane in lanes], fused) if online else lanes[0].trainer
        try:
            restored = _restore(lanes, common)
            if fused:
                print(f"discor_platform: training seeds {[c.seed for c, _, _ in todo]} together")
            loop.run(resumed=restored, governor=threads.governor_for(cfg, hydra_cfg, n_threads, agent))
        finally:
            for lane in lanes:
                lane.close()
        for lane in lanes:
            lane.finished()
    return "finished"


def _restore(lanes, common) -> bool:
    """Load every run at the newest step all of them can read; False when starting fresh."""
    while common:
        loaded = [lane.trainer.checkpointer.load_latest(steps=common) for lane in lanes]
        if not all(loaded):
            break  # some seed can read none of the shared steps
        if len({step for step, _ in loaded}) == 1:
            for lane, r in zip(lanes, loaded):
                lane.restore(r)
            return True
        # a damaged checkpoint in some seed: the newest step every seed could read, or older
        common = {s for s in common if s <= min(step for step, _ in loaded)}
    for lane in lanes:
        lane.restore(None)
    return False
