"""A run's random streams, each named once: a stream is the run's seed joined with its own
constant, so a stream added or drawn more often moves no other (resuming re-creates each)."""
from __future__ import annotations

import numpy as np

TRAIN_STREAM, EVAL_STREAM = 0, 1  # the training and evaluation episodes' seeds (episode_seed)
MC_STREAM = 0x3C                  # the Monte-Carlo check's policy draws
LEARNER_STREAM = 0xDA7A           # the learner's draws: replay batches, exact mode's sampled states
DEVICE_REPLAY_STREAM = 0xDE71CE   # the device replay's own generator (its draws stay on the device)
REWARD_NOISE_STREAM = 0x5EED      # env.reward_noise_std's Gaussian noise
TASK_STREAM = 0x7A5C              # a single MetaWorld task's goal, drawn from its task list


def generator(seed: int, stream: int) -> np.random.Generator:
    return np.random.default_rng([seed, stream])


def episode_seed(seed: int, stream: int, *index: int) -> int:
    """Independent, reproducible seed for one episode (or one draw of a stream): resuming
    re-creates any episode from its seed and its actions, whatever the env's RNG did before."""
    return int(np.random.SeedSequence([seed, stream, *index]).generate_state(1)[0])
