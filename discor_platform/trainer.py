"""The one generic training loop:
collect -> replay.add -> weighting.sample -> agent.update(batch, weights)
        -> weighting.observe -> evaluate -> log -> checkpoint.
It has no algorithm-specific branches; agents, weightings and env suites plug in."""
from __future__ import annotations

import random
import signal
import time
from collections import defaultdict
from typing import Callable, Dict, List

import numpy as np
import torch
from tqdm import tqdm

from discor_platform.envs import EVAL_STREAM, TRAIN_STREAM, episode_seed, obs_dtype, random_actions
from discor_platform.replay.nstep import NStepAdder
from discor_platform.weighting import weight_stats


class RunInterrupted(Exception):
    """A stop signal arrived; the checkpoint is written. ``previous_handler`` is the handler
    that was installed before ours (submitit's requeue handler on SLURM), for the caller
    to hand the signal on to."""

    def __init__(self, signum: int, step: int, previous_handler=None):
        super().__init__(f"stopped by {signal.Signals(signum).name} at step {step}")
        self.signum, self.step, self.previous_handler = signum, step, previous_handler


def _due(prev: int, now: int, every: int) -> bool:
    return now // every > prev // every


class Trainer:
    # SIGUSR1/SIGUSR2: the usual SLURM pre-emption and time-limit signals (submitit: USR2).
    STOP_SIGNALS = (signal.SIGTERM, signal.SIGUSR1, signal.SIGUSR2, signal.SIGINT)

    def __init__(self, cfg, spec, agent, weighting, replay, train_envs, make_eval_env: Callable,
                 checkpointer, eval_log, train_log, extra_sinks=(), device=torch.device("cpu")):
        self.cfg, self.t = cfg, cfg.trainer
        self.spec, self.agent, self.weighting, self.replay = spec, agent, weighting, replay
        self.envs, self.make_eval_env = train_envs, make_eval_env
        self.checkpointer, self.eval_log, self.train_log = checkpointer, eval_log, train_log
        self.sinks = list(extra_sinks)
        self.device = device
        self.seed = int(cfg.seed)
        self.n_envs = train_envs.num_envs
        self.rng = np.random.default_rng([self.seed, 0xDA7A])
        self.adder = NStepAdder(cfg.algo.n_step, cfg.algo.gamma, self.n_envs)
        self.step = 0
        self.updates = 0
        self.last_eval_return = float("nan")
        self._metrics: Dict[str, List[torch.Tensor]] = defaultdict(list)
        self._episodes: List[tuple] = []  # (return, clean return, success) finished since the last log
        self._stop_signal = None
        self._eval_env = None

    # ---- episodes -------------------------------------------------------------------
    def _begin_episodes(self, mask: np.ndarray) -> None:
        seeds = [None] * self.n_envs
        for i in np.flatnonzero(mask):
            self.ep_seed[i] = episode_seed(self.seed, TRAIN_STREAM, int(i), int(self.ep_count[i]))
            self.ep_count[i] += 1
            seeds[i] = self.ep_seed[i]
            self.ep_actions[i], self.ep_return[i], self.ep_clean[i], self.ep_success[i] = [], 0.0, 0.0, False
            self.adder.reset(int(i))
        if mask.all():
            obs, _ = self.envs.reset(seed=seeds)
        else:
            obs, _ = self.envs.reset(seed=seeds, options={"reset_mask": mask})
        self.obs[mask] = obs[mask]

    def _start_fresh(self) -> None:
        n = self.n_envs
        self.ep_seed, self.ep_count = [0] * n, np.zeros(n, np.int64)
        self.ep_actions: List[list] = [[] for _ in range(n)]
        self.ep_return, self.ep_clean = np.zeros(n), np.zeros(n)
        self.ep_success = np.zeros(n, bool)
        space = self.envs.single_observation_space
        self.obs = np.zeros((n, *space.shape), obs_dtype(space))
        self._begin_episodes(np.ones(n, bool))

    def _collect(self) -> None:
        if self.step < self.t.warmup_steps:
            action = random_actions(self.spec, self.rng, self.n_envs)
        else:
            action = self.agent.act(self.obs, deterministic=False, step=self.step)
        next_obs, reward, terminated, truncated, info = self.envs.step(action)
        done = terminated | truncated
        for i in range(self.n_envs):
            self._store(self.adder.push(i, self.obs[i], action[i], reward[i], next_obs[i], terminated[i], truncated[i]))
        clean = info.get("clean_reward", reward)
        success = info.get("success", np.zeros(self.n_envs))
        for i in range(self.n_envs):
            self.ep_actions[i].append(np.asarray(action[i]))
        self.ep_return += reward
        self.ep_clean += clean
        self.ep_success |= np.asarray(success, dtype=float) > 0
        self.obs = next_obs.astype(self.obs.dtype)
        self.step += self.n_envs
        if done.any():
            for i in np.flatnonzero(done):
                self._episodes.append((self.ep_return[i], self.ep_clean[i], bool(self.ep_success[i])))
            self._begin_episodes(done)

    def _store(self, transitions) -> None:
        if transitions:
            idx = self.replay.add(*transitions)
            self.weighting.on_add(idx)

    # ---- learning -------------------------------------------------------------------
    def _updates_due(self, prev: int) -> int:
        """Updates owed for env steps (prev, step] after the warm-up: a function of the step
        alone, so fractional rates (DQN: one update per 4 steps) survive resume."""
        def owed(step: int) -> int:  # updates owed for env steps 1..step
            return int(max(0, step - self.t.warmup_steps + 1) * self.t.updates_per_step)

        return owed(self.step) - owed(prev)

    def _learn(self, prev: int) -> None:
        n = self._updates_due(prev)
        if len(self.replay) < self.cfg.algo.batch_size:
            return
        for _ in range(n):
            idx = self.weighting.sample(self.replay, self.cfg.algo.batch_size, self.rng, self.step)
            batch = self.replay.get(idx, self.device)
            weights = self.weighting.weights(idx, batch, self.agent)
            info = self.agent.update(batch, weights)
            info.update(self.weighting.observe(idx, batch, info, self.agent))
            info.update(weight_stats(weights, info["td_error"]))
            for k, v in info.items():
                if v.dim() == 0:
                    self._metrics[k].append(v)
            self.updates += 1

    # ---- evaluation and logging -------------------------------------------------------
    def evaluate(self) -> None:
        if self._eval_env is None:
            self._eval_env = self.make_eval_env()
        env = self._eval_env
        for task in self.spec.tasks:
            returns, successes = [], []
            for j in range(self.t.eval_episodes):
                # The same evaluation episodes every time: curves differ by the policy only.
                obs, _ = env.reset(seed=episode_seed(self.seed, EVAL_STREAM, j))
                ret, success, done = 0.0, False, False
                while not done:
                    action = self.agent.act(np.asarray(obs)[None], deterministic=True, step=self.step)[0]
                    obs, reward, terminated, truncated, info = env.step(action)
                    ret += float(reward)
                    success |= float(info.get("success", 0.0)) > 0
                    done = terminated or truncated
                returns.append(ret)
                successes.append(success)
            row = {"step": self.step, "task": task, "episodes": len(returns),
                   "return_mean": float(np.mean(returns)), "return_std": float(np.std(returns)),
                   "success_rate": float(np.mean(successes)) if self.spec.has_success else ""}
            self.eval_log.write(row)
            for sink in self.sinks:
                sink.log("eval", row)
        self.last_eval_return = float(np.mean(returns))

    def _log_train(self, elapsed: float, steps: int, updates: int) -> None:
        row = {"step": self.step, "updates": self.updates}
        for k, vals in self._metrics.items():
            row[k] = float(torch.stack(vals).float().mean())
        if self._episodes:
            ep = np.array(self._episodes, dtype=float)
            row.update(train_return_mean=ep[:, 0].mean(), train_clean_return_mean=ep[:, 1].mean(),
                       train_episodes=len(ep))
        row.update(env_steps_per_s=steps / max(elapsed, 1e-9), updates_per_s=updates / max(elapsed, 1e-9))
        self.train_log.write(row)
        for sink in self.sinks:
            sink.log("train", row)
        self._metrics.clear()
        self._episodes.clear()

    # ---- checkpoint state --------------------------------------------------------------
    def state_dict(self) -> dict:
        legacy = np.random.get_state()
        return {
            "step": self.step,
            "updates": self.updates,
            "last_eval_return": self.last_eval_return,
            "agent": self.agent.state_dict(),
            "weighting": self.weighting.state_dict(),
            "replay": self.replay.state_dict(),
            "rng": {
                "trainer": self.rng.bit_generator.state,
                "python": random.getstate(),
                "numpy_legacy": (legacy[0], torch.from_numpy(legacy[1].copy()), *legacy[2:]),
                "torch": torch.get_rng_state(),
            },
            # An env is restored by replaying its episode from the episode's seed.
            "episodes": {
                "seed": list(self.ep_seed),
                "count": torch.from_numpy(self.ep_count.copy()),
                "actions": [torch.from_numpy(np.asarray(a, np.float32).reshape((len(a), *self.envs.single_action_space.shape)))
                            for a in self.ep_actions],
                "obs": torch.from_numpy(self.obs.copy()),
                "finished": [list(map(float, e)) for e in self._episodes],
            },
            "metrics": {k: torch.stack(v) for k, v in self._metrics.items()},
        }

    def load_state_dict(self, state: dict) -> None:
        self.step, self.updates = int(state["step"]), int(state["updates"])
        self.last_eval_return = float(state["last_eval_return"])
        self.agent.load_state_dict(state["agent"])
        self.weighting.load_state_dict(state["weighting"])
        self.replay.load_state_dict(state["replay"])
        ep = state["episodes"]
        n = self.n_envs
        self.ep_seed, self.ep_count = list(ep["seed"]), ep["count"].numpy().copy()
        self.ep_return, self.ep_clean, self.ep_success = np.zeros(n), np.zeros(n), np.zeros(n, bool)
        obs, _ = self.envs.reset(seed=list(self.ep_seed))
        self.obs = obs.astype(obs_dtype(self.envs.single_observation_space))
        self.ep_actions = [[] for _ in range(n)]
        for i, actions in enumerate(ep["actions"]):
            sub = self.envs.envs[i]
            self.adder.reset(i)
            for a in actions.numpy():
                a = a.reshape(self.envs.single_action_space.shape).astype(self.envs.single_action_space.dtype)
                o, r, term, trunc, info = sub.step(a)
                # Rebuild the pending n-step queue; its finished transitions are in the replay already.
                self.adder.push(i, self.obs[i], a, r, o, term, trunc)
                self.obs[i] = o
                self.ep_actions[i].append(a)
                self.ep_return[i] += r
                self.ep_clean[i] += info.get("clean_reward", r)
                self.ep_success[i] |= float(info.get("success", 0.0)) > 0
        if not np.allclose(self.obs, ep["obs"].numpy(), atol=1e-5):
            raise RuntimeError("the environment did not replay to its checkpointed state (it is not "
                               "deterministic given its seed and actions); cannot resume exactly")
        self._episodes = [tuple(e) for e in ep["finished"]]
        self._metrics = defaultdict(list, {k: list(v.unbind(0)) for k, v in state["metrics"].items()})
        rng = state["rng"]
        self.rng.bit_generator.state = rng["trainer"]
        random.setstate(rng["python"])
        leg = rng["numpy_legacy"]
        np.random.set_state((leg[0], leg[1].numpy(), *leg[2:]))
        torch.set_rng_state(rng["torch"])

    def checkpoint(self) -> None:
        self.checkpointer.save(self.step, self.state_dict())

    # ---- the loop ---------------------------------------------------------------------
    def _on_signal(self, signum, frame):
        if signum == signal.SIGINT and self._stop_signal is not None:
            raise KeyboardInterrupt  # a second Ctrl-C: stop now, the last checkpoint stays
        self._stop_signal = signum

    def run(self, resumed: bool) -> None:
        if not resumed:
            self._start_fresh()
            self.evaluate()
        old = {}
        for s in self.STOP_SIGNALS:
            try:
                old[s] = signal.signal(s, self._on_signal)
            except ValueError:  # not the main thread: the launcher handles signals
                pass
        bar = tqdm(total=self.t.total_steps, initial=self.step, unit="step", dynamic_ncols=True,
                   disable=not self.t.progress_bar, mininterval=1.0)
        t0, s0, u0 = time.perf_counter(), self.step, self.updates
        try:
            while self.step < self.t.total_steps:
                if self._stop_signal is not None:
                    self.checkpoint()
                    raise RunInterrupted(self._stop_signal, self.step, old.get(self._stop_signal))
                prev = self.step
                self._collect()
                self._learn(prev)
                if _due(prev, self.step, self.t.log_every):
                    now = time.perf_counter()
                    self._log_train(now - t0, self.step - s0, self.updates - u0)
                    bar.set_postfix(updates=self.updates, updates_per_s=f"{(self.updates - u0) / (now - t0 + 1e-9):.0f}",
                                    last_eval=f"{self.last_eval_return:.1f}", refresh=False)
                    t0, s0, u0 = now, self.step, self.updates
                if _due(prev, self.step, self.t.eval_every) or self.step >= self.t.total_steps:
                    self.evaluate()
                if _due(prev, self.step, self.t.checkpoint_every) or self.step >= self.t.total_steps:
                    self.checkpoint()
                bar.update(self.step - prev)
        finally:
            bar.close()
            for s, h in old.items():
                signal.signal(s, h)
        if self._stop_signal is not None:
            # The last iteration finished the run while a signal was pending.
            self._stop_signal = None
