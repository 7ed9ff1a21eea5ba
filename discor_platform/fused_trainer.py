"""K seeds of one configuration in one process: each seed is a full single run (its own
environments, replay, training distribution, evaluator, logs, checkpoints and RNG streams;
a ``Trainer`` each), and only the network passes are shared: one call of the fused agent
(agents/fused.py) on the K batches stacked per update, and one policy forward on the K
seeds' observations per env step. Env steps, replay writes, logging, evaluation and
checkpoints are the single-seed Trainer's own code, run per seed."""
from __future__ import annotations

from typing import List

import numpy as np
import torch

from discor_platform.loop import drive
from discor_platform.trainer import Trainer
from discor_platform.weighting import weight_stats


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


class FusedTrainer:
    """The seeds' Trainers driven as one loop (loop.drive): the first seed's clock, signals
    and progress bar; every seed's own logging, evaluation and checkpoints."""

    def __init__(self, lanes: List[Trainer], agent, weighting=None):
        """``weighting``: a fused training distribution (DisCor), else each seed's own
        (uniform, PER: sampling and priorities are per seed and cheap) is used."""
        self.lanes, self.agent, self.weighting = lanes, agent, weighting
        self.governor = None  # threads.Governor (run.py)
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
        self._act()
        for t in lanes:
            t.collect()
        lanes[0].replay.flush()  # device replays: one copy of every seed's rows (one shared staging)
        if any(t.step != lanes[0].step for t in lanes):  # the same envs and settings: cannot happen
            raise RuntimeError(f"seeds out of step: {[t.step for t in lanes]}")
        self._learn(prev)

    def run(self, resumed: bool) -> None:
        drive(self, resumed, desc=f"{len(self.lanes)} seeds")

    # ---- what fusing changes ------------------------------------------------------------
    def _act(self) -> None:
        """One stacked policy forward for every seed's next env step (instead of K small
        ones); each seed's source then steps its envs with its slice."""
        lanes = self.lanes
        obs = [getattr(t.source, "obs_to_act", lambda step: None)(t.step) for t in lanes]
        if any(o is None for o in obs):
            return  # warm-up (random actions) or a source that does not act
        actions = self.agent.act(np.stack(obs), deterministic=False, step=lanes[0].step)
        for t, o, a in zip(lanes, obs, actions):
            t.agent.plan(o, a)

    def _learn(self, prev: int) -> None:
        lanes = self.lanes
        n = lanes[0].updates_due(prev)
        if not all(t.replay.can_sample(self.batch_size) for t in lanes):
            return
        for _ in range(n):
            idx = [t.weighting.sample(t.replay, self.batch_size, t.rng, t.step) for t in lanes]
            batches = [t.replay.get(i, self.device) for t, i in zip(lanes, idx)]
            batch = {key: torch.stack([b[key] for b in batches]) for key in batches[0]}
            if self.weighting is not None:
                weights = self.weighting.weights(None, batch, self.agent)
            else:
                weights = torch.stack([t.weighting.weights(i, b, t.agent) for t, i, b in zip(lanes, idx, batches)])
            info = self.agent.update(batch, weights)
            if self.weighting is not None:
                info.update(self.weighting.observe(None, batch, info, self.agent))
            if not lanes[0].weighting.equal_weights:
                info.update(weight_stats(weights, info["td_error"]))  # every seed's in one pass
            for k, t in enumerate(lanes):
                info_k = _seed(info, k)
                if self.weighting is None:
                    info_k.update(t.weighting.observe(idx[k], batches[k], info_k, t.agent))
                t.record_update(info_k, None)
