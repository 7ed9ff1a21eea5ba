"""Online collection from a vector of environments, with per-episode seeds so that a
resumed run re-creates each live episode from its seed and its recorded actions."""
from __future__ import annotations

from typing import List

import numpy as np
import torch

from discor_platform.envs import obs_dtype, random_actions
from discor_platform.streams import TRAIN_STREAM, episode_seed
from discor_platform.replay.nstep import NStepAdder


class OnlineSource:
    def __init__(self, envs, spec, seed: int, rng: np.random.Generator, adder: NStepAdder, warmup_steps: int):
        self.envs, self.spec, self.seed, self.rng = envs, spec, seed, rng
        self.adder, self.warmup_steps = adder, warmup_steps
        self.n_envs = envs.num_envs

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

    def start(self) -> None:
        n = self.n_envs
        self.ep_seed, self.ep_count = [0] * n, np.zeros(n, np.int64)
        self.ep_actions: List[list] = [[] for _ in range(n)]
        self.ep_return, self.ep_clean = np.zeros(n), np.zeros(n)
        self.ep_success = np.zeros(n, bool)
        space = self.envs.single_observation_space
        self.obs = np.zeros((n, *space.shape), obs_dtype(space))
        self._begin_episodes(np.ones(n, bool))

    def obs_to_act(self, step: int):
        """The observations ``collect`` at ``step`` will ask the agent to act on (None: the
        warm-up's random actions), for several seeds to act in one forward (online_loop.py)."""
        return None if step < self.warmup_steps else self.obs

    def collect(self, agent, step: int):
        """One step of every env; returns (env steps, finished transitions to store,
        finished episodes as (return, clean return, success))."""
        if step < self.warmup_steps:
            action = random_actions(self.spec, self.rng, self.n_envs)
        else:
            action = agent.act(self.obs, deterministic=False, step=step)
        next_obs, reward, terminated, truncated, info = self.envs.step(action)
        done = terminated | truncated
        finished = [self.adder.push(i, self.obs[i], action[i], reward[i], next_obs[i], terminated[i], truncated[i])
                    for i in range(self.n_envs)]
        clean = info.get("clean_reward", reward)
        success = info.get("success", np.zeros(self.n_envs))
        for i in range(self.n_envs):
            self.ep_actions[i].append(np.asarray(action[i]))
        self.ep_return += reward
        self.ep_clean += clean
        self.ep_success |= np.asarray(success, dtype=float) > 0
        self.obs = next_obs.astype(self.obs.dtype)
        episodes = [(self.ep_return[i], self.ep_clean[i], bool(self.ep_success[i])) for i in np.flatnonzero(done)]
        if episodes:
            self._begin_episodes(done)
        return self.n_envs, finished, episodes

    def state_dict(self) -> dict:
        shape = self.envs.single_action_space.shape
        return {
            # An env is restored by replaying its episode from the episode's seed.
            "seed": list(self.ep_seed),
            "count": torch.from_numpy(self.ep_count.copy()),
            "actions": [torch.from_numpy(np.asarray(a, np.float32).reshape((len(a), *shape))) for a in self.ep_actions],
            "obs": torch.from_numpy(self.obs.copy()),
        }

    def load_state_dict(self, ep: dict) -> None:
        n = self.n_envs
        space = self.envs.single_action_space
        self.ep_seed, self.ep_count = list(ep["seed"]), ep["count"].numpy().copy()
        self.ep_return, self.ep_clean, self.ep_success = np.zeros(n), np.zeros(n), np.zeros(n, bool)
        obs, _ = self.envs.reset(seed=list(self.ep_seed))
        self.obs = obs.astype(obs_dtype(self.envs.single_observation_space))
        self.ep_actions = [[] for _ in range(n)]
        for i, actions in enumerate(ep["actions"]):
            sub = self.envs.envs[i]
            self.adder.reset(i)
            for a in actions.numpy():
                a = a.reshape(space.shape).astype(space.dtype)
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

    def close(self) -> None:
        self.envs.close()
