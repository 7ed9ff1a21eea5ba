"""``seeds=K`` (seeds seed .. seed+K-1) or ``seeds=[a,b,...]``: several seeds of one
configuration trained in one process with their networks fused (fused_trainer.py). Each
seed writes the run directory a single run of that seed writes (the same path, config,
logs and checkpoints), so the results pipeline, resume and a later single-seed command all
see ordinary runs. Every seed's directory is checked before anything is written."""
from __future__ import annotations

from typing import List

from omegaconf import DictConfig

from discor_platform import rundir, run_lock, threads
from discor_platform.config.errors import ConfigError
from discor_platform.fused_trainer import FusedTrainer, SeedView
from discor_platform.lane import build_lane
from discor_platform.lifecycle import check_run_dir, open_run_dir, record_outcome
from discor_platform.rundir import seed_dirs, seed_list


def _seed_cfg(cfg: DictConfig, seed: int) -> DictConfig:
    """The configuration a single run of ``seed`` has."""
    one = cfg.copy()
    one.seed, one.seeds = seed, 0
    return one


def _seed_overrides(overrides, seed: int) -> List[str]:
    kept = [o for o in overrides if rundir._override_key(o) not in ("seed", "seeds")]
    return kept + [f"seed={seed}"]


def _common_checkpoints(todo) -> set | None:
    """The checkpoint steps every seed has (None: no seed has one); a mixture refuses."""
    steps = {seed: set(lane_ckpt.steps()) for seed, lane_ckpt in todo}
    if not any(steps.values()):
        return None
    common = set.intersection(*steps.values())
    if not common:
        at = ", ".join(f"seed {s}: {max(v) if v else 'none'}" for s, v in steps.items())
        raise ConfigError(f"the seeds' checkpoints are at different steps ({at}), so they cannot resume together; "
                          "resume each with seed=<n> (no seeds=), or pass the seeds that share a step")
    return common


def _plan(cfg: DictConfig, hydra_cfg, seeds, say: bool = True):
    """(the seeds still to train as (cfg, dir, RunInfo), their common checkpoint steps), or
    None when every seed has finished. Reads only: every check before any write."""
    from discor_platform.checkpoint import Checkpointer

    cfgs = [_seed_cfg(cfg, s) for s in seeds]
    checked = [(c, d, check_run_dir(c, d, say)) for c, d in zip(cfgs, seed_dirs(cfg, hydra_cfg, seeds))]
    todo = [(c, d, info) for c, d, info in checked if info is not None]
    if not todo:
        return None
    return todo, _common_checkpoints([(c.seed, Checkpointer(d / "checkpoints", c.trainer.keep_checkpoints))
                                      for c, d, _ in todo])


def run_seeds(cfg: DictConfig, hydra_cfg) -> str:
    seeds = seed_list(cfg)
    plan = _plan(cfg, hydra_cfg, seeds)  # refusals and finished seeds leave no lock file
    if plan is None:
        return "already finished"
    with run_lock.hold([d for _, d, _ in plan[0]]):
        plan = _plan(cfg, hydra_cfg, seeds, say=False)  # again, now that no other process can change them
        if plan is None:
            return "already finished"
        return _train_seeds(cfg, hydra_cfg, *plan)


def _train_seeds(cfg: DictConfig, hydra_cfg, todo, common) -> str:
    overrides = list(hydra_cfg.overrides.task)
    for c, d, info in todo:
        open_run_dir(c, hydra_cfg, d, info, _seed_overrides(overrides, c.seed))
    choices = dict(hydra_cfg.runtime.choices)
    with record_outcome([info for _, _, info in todo], [d for _, d, _ in todo]):
        # resumed seeds keep the threads they started with (threads.choose), if they agree
        previous = {info.data.get("torch_threads") for _, _, info in todo}
        n_threads = threads.choose(cfg, hydra_cfg, previous.pop() if len(previous) == 1 else None)
        lanes = [build_lane(c, d, info, choices, n_threads, wandb_reinit="create_new") for c, d, info in todo]
        trainers = [lane.trainer for lane in lanes]
        agents = [t.agent for t in trainers]
        agent = type(agents[0]).fuse(agents)
        weightings = [t.weighting for t in trainers]
        fuse = getattr(type(weightings[0]), "fuse", None)
        weighting = fuse(weightings, agent) if fuse else None
        for k, t in enumerate(trainers):
            t.agent = SeedView(agent, k, agents[k])
            if weighting is not None:
                t.weighting = SeedView(weighting, k, weightings[k])
        try:
            restored = _restore(lanes, common)
            print(f"discor_platform: training seeds {[c.seed for c, _, _ in todo]} together")
            fused = FusedTrainer(trainers, agent, weighting)
            fused.governor = threads.governor_for(cfg, hydra_cfg, n_threads, agents[0])
            fused.run(resumed=restored)
        finally:
            for lane in lanes:
                lane.close()
        for lane in lanes:
            lane.finished()
    return "finished"




def _restore(lanes, common) -> bool:
    """Load every seed at the newest step all of them can read; False when starting fresh."""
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
