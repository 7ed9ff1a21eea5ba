"""What every training loop shares, whatever one of its steps does (trainer.py: env steps
and replay updates; exact_fqi.py: one exact FQI iteration): the update metrics and their
train.csv rows, evaluation, checkpoints of the whole state with every RNG, stop signals
(checkpoint, then RunInterrupted), the heartbeat and the progress bar. A subclass says what
one step is (``advance``), what starts a fresh run (``start``) and what state it adds."""
from __future__ import annotations

import math
import signal
import sys
import time
from collections import defaultdict
from typing import Dict, List

import numpy as np
import torch
from tqdm import tqdm

from discor_platform.progress import EvaluationLines

from discor_platform import rng_state
from discor_platform.sweep_parent import watch_if_sweep_worker
from discor_platform.weighting import UNIFORM_WEIGHT_STATS, weight_stats


class RunInterrupted(Exception):
    """A stop signal arrived; the checkpoint is written. ``previous_handler`` is the handler
    that was installed before ours (submitit's requeue handler on SLURM), for the caller
    to hand the signal on to."""

    def __init__(self, signum: int, step: int, previous_handler=None):
        super().__init__(f"stopped by {signal.Signals(signum).name} at step {step}")
        self.signum, self.step, self.previous_handler = signum, step, previous_handler


class RunDiverged(Exception):
    """A logged quantity or a parameter is no longer finite: training can only make NaNs from
    here. Checked once per log window (its values are on the host by then)."""

    def __init__(self, run_dir, step: int, quantity: str):
        super().__init__(f"diverged at step {step}: {quantity} is not finite")
        self.run_dir, self.step, self.quantity = run_dir, step, quantity


def first_non_finite(row: dict, state) -> str | None:
    """The first non-finite number of a log row, else of the agent's state (its networks and
    optimisers), by name; None when all are finite."""
    for key, value in row.items():
        if isinstance(value, float) and not math.isfinite(value):
            return key
    stack = [("agent", state)]
    while stack:
        name, node = stack.pop()
        if isinstance(node, torch.Tensor):
            if node.is_floating_point() and not bool(torch.isfinite(node).all()):
                return f"{name} (a parameter or optimiser state)"
        elif isinstance(node, dict):
            stack.extend((f"{name}.{k}", v) for k, v in reversed(list(node.items())))
        elif isinstance(node, (list, tuple)):
            stack.extend((f"{name}[{i}]", v) for i, v in reversed(list(enumerate(node))))
    return None


# How often a training run says it is alive (run.json "heartbeat"); the report calls a run
# "stopped" once its heartbeat is a few periods old.
HEARTBEAT_S = 30.0


def window(values: List[torch.Tensor]) -> torch.Tensor:
    """A metric's values since the last log row, stacked where its newest value is: a resumed
    window's first values come from the checkpoint on the CPU, the new ones from the learner's
    device (or the host: PER's host-side metrics beside a GPU learner)."""
    where = values[-1].device
    return torch.stack([v.to(where) for v in values])


def _due(prev: int, now: int, every: int) -> bool:
    return now // every > prev // every


class Loop:
    # SIGUSR1/SIGUSR2: the usual SLURM pre-emption and time-limit signals (submitit: USR2).
    STOP_SIGNALS = (signal.SIGTERM, signal.SIGUSR1, signal.SIGUSR2, signal.SIGINT)

    def __init__(self, cfg, agent, weighting, evaluator, checkpointer, eval_log, train_log,
                 rng: np.random.Generator, extra_sinks=(), device=torch.device("cpu"), heartbeat=None):
        self.cfg, self.t = cfg, cfg.trainer
        self._say = None  # progress.EvaluationLines, made at the first evaluation with the bar off
        # Read every step: plain numbers, not OmegaConf reads (benchmarks/README.md).
        t = self.t
        self.total_steps, self.log_every, self.eval_every = int(t.total_steps), int(t.log_every), int(t.eval_every)
        self.checkpoint_every = int(t.checkpoint_every)
        self.agent, self.weighting, self.evaluator = agent, weighting, evaluator
        self.checkpointer, self.eval_log, self.train_log = checkpointer, eval_log, train_log
        self.sinks = list(extra_sinks)
        self.device = device
        self.rng = rng  # one checkpointed stream for the loop's draws (shared with an online source)
        self.step = 0
        self.updates = 0
        self._metrics: Dict[str, List[torch.Tensor]] = defaultdict(list)
        self._equal_weight_stats = {k: torch.tensor(v, device=device) for k, v in UNIFORM_WEIGHT_STATS.items()}
        self._episodes: List[tuple] = []  # (return, clean return, success) finished since the last log
        self.stop_signal = None
        self.heartbeat = heartbeat  # called at most every HEARTBEAT_S while training (run.json's heartbeat)
        self._last_beat = 0.0

    # ---- what a subclass defines ----------------------------------------------------------
    def start(self) -> None:
        """Before the first step of a fresh (not resumed) run."""

    def advance(self) -> None:
        """One step of the loop: ``self.step`` moves on, updates are recorded."""
        raise NotImplementedError

    def parts_state(self) -> dict:
        """The subclass's own parts in the checkpoint (replay, data source)."""
        return {}

    def load_parts_state(self, state: dict) -> None:
        pass

    @property
    def last_eval_return(self) -> float:
        return self.evaluator.last_return

    def record_update(self, info: Dict[str, torch.Tensor], weights: torch.Tensor | None) -> None:
        """Keep an update's scalar metrics (and the weights' statistics) for the next log row;
        ``weights`` None: the statistics are in ``info`` already (online_loop.py)."""
        if self.weighting.equal_weights:
            info.update(self._equal_weight_stats)
        elif weights is not None:
            info.update(weight_stats(weights, info["td_error"]))
        for k, v in info.items():
            if v.dim() == 0:
                self._metrics[k].append(v)
        self.updates += 1

    # ---- evaluation and logging -------------------------------------------------------
    def evaluate(self) -> None:
        for row in self.evaluator.evaluate(self.agent, self.step):
            self.eval_log.write(row)
            for sink in self.sinks:
                sink.log("eval", row)
        if not self.t.progress_bar:  # a preset's long run, which would say nothing until it ends
            if self._say is None:
                self._say = EvaluationLines(self.checkpointer.dir.parent, self.total_steps)
            self._say(self.step, self.last_eval_return)

    def _log_train(self, elapsed: float, steps: int, updates: int, to_sinks: bool = True) -> None:
        row = {"step": self.step, "updates": self.updates}
        for k, vals in self._metrics.items():
            row[k] = float(window(vals).float().mean())
        if self._episodes:
            ep = np.array(self._episodes, dtype=float)
            row.update(train_return_mean=ep[:, 0].mean(), train_clean_return_mean=ep[:, 1].mean(),
                       train_episodes=len(ep))
        row.update(env_steps_per_s=steps / max(elapsed, 1e-9), updates_per_s=updates / max(elapsed, 1e-9),
                   torch_threads=torch.get_num_threads())
        self.train_log.write(row)
        for sink in self.sinks if to_sinks else ():
            sink.log("train", row)
        self._metrics.clear()
        self._episodes.clear()
        bad = first_non_finite(row, self.agent.state_dict())  # the row written first: it shows the NaNs
        if bad is not None:
            raise RunDiverged(self.checkpointer.dir.parent, self.step, bad)

    # ---- checkpoint state --------------------------------------------------------------
    def state_dict(self) -> dict:
        return {
            "step": self.step,
            "updates": self.updates,
            "agent": self.agent.state_dict(),
            "weighting": self.weighting.state_dict(),
            "evaluator": self.evaluator.state_dict(),
            "rng": rng_state.capture(self.rng, self.device),
            **self.parts_state(),
            "episodes_finished": [list(map(float, e)) for e in self._episodes],
            "metrics": {k: window(v) for k, v in self._metrics.items()},  # a resumed window too (on the CPU)
        }

    def load_state_dict(self, state: dict) -> None:
        self.step, self.updates = int(state["step"]), int(state["updates"])
        self.agent.load_state_dict(state["agent"])
        self.weighting.load_state_dict(state["weighting"])
        self.evaluator.load_state_dict(state["evaluator"])
        self.load_parts_state(state)
        self._episodes = [tuple(e) for e in state["episodes_finished"]]
        self._metrics = defaultdict(list, {k: list(v.unbind(0)) for k, v in state["metrics"].items()})
        rng_state.restore(state["rng"], self.rng, self.device, int(self.cfg.seed))

    def checkpoint(self) -> None:
        self.checkpointer.save(self.step, self.state_dict())

    # ---- the loop ---------------------------------------------------------------------
    def _on_signal(self, signum, frame):
        if signum == signal.SIGINT and self.stop_signal is not None:
            raise KeyboardInterrupt  # a second Ctrl-C: stop now, the last checkpoint stays
        self.stop_signal = signum

    def install_signal_handlers(self) -> dict:
        """Our stop handler for each stop signal; returns the handlers it replaced."""
        old = {}
        for s in self.STOP_SIGNALS:
            try:
                old[s] = signal.signal(s, self._on_signal)
            except ValueError:  # not the main thread: the launcher handles signals
                pass
        return old

    def start_clock(self) -> None:
        self._clock = (time.perf_counter(), self.step, self.updates)

    @property
    def has_pending_log(self) -> bool:
        """Updates or episodes since the last train.csv row."""
        return bool(self._metrics or self._episodes)

    def log_partial(self, to_sinks: bool = True) -> None:
        """Write the window logged so far (a run's last, or one cut by a stop signal), so a
        run shorter than log_every still has a training log. At a stop signal only to
        train.csv: the signal may have stopped a sink's own service (wandb's) too."""
        if self.has_pending_log:
            now = time.perf_counter()
            t0, s0, u0 = self._clock
            self._log_train(now - t0, self.step - s0, self.updates - u0, to_sinks)
            self.start_clock()

    def after_learning(self, prev: int, bar=None) -> None:
        """Log, evaluate and checkpoint when due after steps (prev, step]; the run's last
        step logs its partial window too."""
        if self.heartbeat is not None and time.monotonic() - self._last_beat >= HEARTBEAT_S:
            self._last_beat = time.monotonic()
            self.heartbeat()
        if not _due(prev, self.step, self.log_every) and self.step >= self.total_steps:
            self.log_partial()
        if _due(prev, self.step, self.log_every):
            now = time.perf_counter()
            t0, s0, u0 = self._clock
            self._log_train(now - t0, self.step - s0, self.updates - u0)
            if bar is not None:
                bar.set_postfix(updates=self.updates, updates_per_s=f"{(self.updates - u0) / (now - t0 + 1e-9):.0f}",
                                last_eval=f"{self.last_eval_return:.1f}", refresh=False)
            self.start_clock()
        if _due(prev, self.step, self.eval_every) or self.step >= self.total_steps:
            self.evaluate()
        if _due(prev, self.step, self.checkpoint_every) or self.step >= self.total_steps:
            self.checkpoint()

    def begin(self) -> None:
        """A fresh run's start: the first evaluation is of the untrained agent (step 0)."""
        self.start()
        self.evaluate()

    def run(self, resumed: bool, governor=None) -> None:
        drive(self, resumed, governor)


def drive(loop, resumed: bool, governor=None, desc: str | None = None) -> None:
    """Run ``loop`` (online_loop.OnlineLoop, or a Loop such as exact FQI) to its last
    step: at a stop signal checkpoint, write the pending log window and raise RunInterrupted.
    ``governor``: a threads.Governor whose torch threads follow the machine's load, or None."""
    if not resumed:
        loop.begin()
    old = loop.install_signal_handlers()
    orphaned = watch_if_sweep_worker()  # a local sweep's worker: stop once the sweep is gone
    bar = tqdm(total=loop.total_steps, initial=loop.step, unit="step", dynamic_ncols=True,
               disable=not loop.t.progress_bar, mininterval=1.0, desc=desc)
    loop.start_clock()
    try:
        while loop.step < loop.total_steps:
            if orphaned is not None and loop.stop_signal is None and orphaned.gone():
                try:
                    print("discor_platform: the sweep that started this run has exited; stopping at a checkpoint "
                          "(re-run the sweep to resume)", file=sys.stderr, flush=True)
                except OSError:  # its stderr may have been a pipe to the sweep
                    pass
                loop.stop_signal = signal.SIGTERM
            stop = loop.stop_signal
            if stop is not None:
                loop.checkpoint()  # with the pending window, which the resumed run logs
                loop.log_partial(to_sinks=False)  # dropped again on resume (lane.py)
                raise RunInterrupted(stop, loop.step, old.get(stop))
            if governor is not None:
                governor.tick()
            prev = loop.step
            loop.advance()
            loop.after_learning(prev, bar)
            bar.update(loop.step - prev)
    finally:
        bar.close()
        for s, h in old.items():
            signal.signal(s, h)
    loop.stop_signal = None  # the last step finished the run while a signal was pending
