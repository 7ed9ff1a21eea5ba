"""The one online runtime: K >= 1 seeds of one configuration driven as one loop (loop.drive); a
single run is a group of one. Each seed is a full run, a ``Trainer`` (trainer.py: its own
environments, replay, training distribution, evaluator, logs, checkpoints and RNG streams); env
steps, replay writes, logging, evaluation and checkpoints are each seed's own code. Fused
(``seeds=``), the network passes are shared: one call of the fused agent (agents/fused.py) on the
K batches stacked per update, and one policy forward on the K seeds' observations per env step."""
from __future__ import annotations

from typing import List

import numpy as np
import torch

from discor_platform.loop import drive
from discor_platform.replay import staging
from discor_platform.replay.device import DeviceReplay
from discor_platform.trainer import Trainer
from discor_platform.weighting import learning_step, per_seed_update, weight_stats


class SeedView:
    """Seed k of a fused agent or weighting, as its Trainer sees it: the single-seed object
    (whose tensors are views of the stacks) for everything, except that its state is read
    and written through the fused optimisers."""

    def __init__(self, fused, k: int, single):
        self._fused, self._k, self._single = fused, k, single
        self._planned = None  # (observations, actions) acted on for all seeds at once

    def __getattr__(self, name):
        return getattr(self._single, name)

    def plan(self, obs, actions) -> None:
        self._planned = (obs, actions)

    def act(self, obs, deterministic: bool, step: int = 0):
        """The actions planned for exactly these observations, else the seed's own forward
        (evaluation: deterministic)."""
        planned, self._planned = self._planned, None
        if planned is not None and planned[0] is obs and not deterministic:
            return planned[1]
        return self._single.act(obs, deterministic, step)

    def state_dict(self) -> dict:
        return self._fused.seed_state_dict(self._k)

    def load_state_dict(self, state: dict) -> None:
        self._fused.load_seed_state_dict(self._k, state)


def _seed(info: dict, k: int) -> dict:
    return {name: v[k] for name, v in info.items()}


def _stack(values: list):
    """K seeds' batches (dicts of tensors) or weights, stacked on a leading seed axis."""
    if isinstance(values[0], dict):
        return {key: torch.stack([v[key] for v in values]) for key in values[0]}
    return torch.stack(values)


class OnlineLoop:
    """The seeds' Trainers driven as one loop (loop.drive): the first seed's clock, signals and
    progress bar; every seed's own logging, evaluation and checkpoints. ``fused``: the seeds'
    networks stacked into one fused agent (and DisCor's error models into one fused weighting),
    each Trainer then seeing its seed through a SeedView (``seeds=``, even of one seed); else a
    single run's own agent and weighting, as they are."""

    def __init__(self, lanes: List[Trainer], fused: bool):
        self.lanes, self.fused = lanes, fused
        # ``weighting``: a fused training distribution (DisCor), else each seed's own (uniform,
        # PER: sampling and priorities are per seed and cheap) is used
        self.agent, self.weighting = _fuse(lanes) if fused else (lanes[0].agent, None)
        self.per_seed = fused and self.weighting is None  # each seed's own distribution, one fused agent
        self.batch_size = lanes[0].batch_size
        self.device = lanes[0].device
        first = lanes[0]
        self.t, self.total_steps = first.t, first.total_steps

    # ---- the loop protocol of loop.drive, over the seeds ------------------------------
    @property
    def step(self) -> int:
        return self.lanes[0].step

    @property
    def stop_signal(self):
        return self.lanes[0].stop_signal  # one handler for the process: the first seed's

    @stop_signal.setter
    def stop_signal(self, value) -> None:
        self.lanes[0].stop_signal = value

    def install_signal_handlers(self) -> dict:
        return self.lanes[0].install_signal_handlers()

    def begin(self) -> None:
        for t in self.lanes:
            t.begin()

    def start_clock(self) -> None:
        for t in self.lanes:
            t.start_clock()

    def checkpoint(self) -> None:
        for t in self.lanes:
            t.checkpoint()

    def log_partial(self, to_sinks: bool = True) -> None:
        for t in self.lanes:
            t.log_partial(to_sinks)

    def after_learning(self, prev: int, bar=None) -> None:
        for t in self.lanes:
            t.after_learning(prev, bar if t is self.lanes[0] else None)

    def advance(self) -> None:
        lanes, prev = self.lanes, self.step
        if self.fused:
            self._act()
        for t in lanes:
            t.collect()
        lanes[0].replay.flush()  # device replays: one copy of every seed's rows (one shared staging)
        if any(t.step != lanes[0].step for t in lanes):  # the same envs and settings: cannot happen
            raise RuntimeError(f"seeds out of step: {[t.step for t in lanes]}")
        self._learn(prev)

    def run(self, resumed: bool, governor=None) -> None:
        drive(self, resumed, governor, desc=f"{len(self.lanes)} seeds" if self.fused else None)

    # ---- what fusing changes ------------------------------------------------------------
    def _act(self) -> None:
        """One stacked policy forward for every seed's next env step (instead of K small
        ones); each seed's source then steps its envs with its slice."""
        lanes = self.lanes
        obs = [t.source.obs_to_act(t.step) for t in lanes]
        if any(o is None for o in obs):
            return  # warm-up: random actions
        actions = self.agent.act(np.stack(obs), deterministic=False, step=lanes[0].step)
        for t, o, a in zip(lanes, obs, actions):
            t.agent.plan(o, a)

    def _learn(self, prev: int) -> None:
        """The learning steps owed for env steps (prev, step], for one seed or K stacked."""
        lanes, fused = self.lanes, self.fused
        n = lanes[0].updates_due(prev)
        if not all(t.replay.can_sample(self.batch_size) for t in lanes):
            return
        for _ in range(n):
            idx = [t.weighting.sample(t.replay, self.batch_size, t.rng, t.step) for t in lanes]
            batches = [t.replay.get(i, self.device) for t, i in zip(lanes, idx)]
            batch = _stack(batches) if fused else batches[0]
            if self.per_seed:
                info, weights, carries = per_seed_update([t.weighting for t in lanes], [t.agent for t in lanes],
                                                         self.agent, idx, batches, batch)
            else:  # one distribution: the fused one (DisCor's), or a single run's own
                one = self.weighting if fused else lanes[0].weighting
                info, weights = learning_step(one, self.agent, None if fused else idx[0], batch)
            # every seed's statistics in one pass (equal weights': Loop.record_update's constants)
            stats = {} if lanes[0].weighting.equal_weights else weight_stats(weights, info["td_error"])
            for k, t in enumerate(lanes):
                info_k = _seed(info, k) if fused else info
                if self.per_seed:
                    info_k.update(t.weighting.observe(idx[k], batches[k], info_k, t.agent, carries[k]))
                info_k.update(_seed(stats, k) if fused else stats)
                t.record_update(info_k, None)


def _fuse(trainers):
    """(the fused agent, the fused weighting or None); each Trainer's agent and weighting are
    replaced by its seed's SeedView."""
    agents = [t.agent for t in trainers]
    agent = type(agents[0]).fuse(agents)
    weightings = [t.weighting for t in trainers]
    fuse = type(weightings[0]).fuse
    weighting = fuse(weightings, agent) if fuse else None
    if isinstance(trainers[0].replay, DeviceReplay):
        staging.share([t.replay for t in trainers])  # one copy per env step for all seeds
    for k, t in enumerate(trainers):
        t.agent = SeedView(agent, k, agents[k])
        if weighting is not None:
            t.weighting = SeedView(weighting, k, weightings[k])
    return agent, weighting
