"""One seed of an online run (deep RL and tabular sampled mode): its data source, replay and
training distribution, and what loop.py gives every run (logging, evaluation, checkpoints and
stop signals, shared with exact FQI). online_loop.py drives one or K of them:
source.collect -> replay.add -> weighting.sample -> weighting.weights -> agent.update(batch, weights, proposal)
        -> weighting.observe -> evaluator.evaluate -> log -> checkpoint.
It has no algorithm-specific branches; agents, weightings, data sources and evaluators plug in."""
from __future__ import annotations

import torch

from discor_platform.loop import Loop


class Trainer(Loop):
    def __init__(self, cfg, agent, weighting, replay, source, evaluator, checkpointer, eval_log, train_log,
                 rng, extra_sinks=(), device=torch.device("cpu"), heartbeat=None):
        super().__init__(cfg, agent, weighting, evaluator, checkpointer, eval_log, train_log, rng,
                         extra_sinks, device, heartbeat)
        t = self.t
        self.batch_size = int(cfg.algo.batch_size)
        self.warmup_steps, self.updates_per_step = int(t.warmup_steps), float(t.updates_per_step)
        self.replay, self.source = replay, source

    def start(self) -> None:
        self.source.start()

    def collect(self) -> None:
        steps, finished, episodes = self.source.collect(self.agent, self.step)
        for transitions in finished:
            if transitions:
                idx = self.replay.add(*transitions)
                self.weighting.on_add(idx)
        self._episodes.extend(episodes)
        self.step += steps

    def updates_due(self, prev: int) -> int:
        """Updates owed for env steps (prev, step] after the warm-up: a function of the step
        alone, so fractional rates (DQN: one update per 4 steps) survive resume."""
        def owed(step: int) -> int:  # updates owed for env steps 1..step
            return int(max(0, step - self.warmup_steps + 1) * self.updates_per_step)

        return owed(self.step) - owed(prev)

    def parts_state(self) -> dict:
        return {"replay": self.replay.state_dict(), "source": self.source.state_dict()}

    def load_parts_state(self, state: dict) -> None:
        self.replay.load_state_dict(state["replay"])
        self.source.load_state_dict(state["source"])
