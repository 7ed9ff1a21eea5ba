"""The cost of the Monte-Carlo error check (trainer.mc_value_error): one evaluation of a
DisCor-SAC agent on Pendulum (10 episodes of 200 steps) with and without the check (10 episodes
of its own, 200 + 688 steps of the stochastic policy each), in the same process, medians of
repeats; the ratio is what the check adds to an evaluation.

    python benchmarks/mc_error_cost.py [--repeats 7] [--episodes 10]
"""
from __future__ import annotations

import argparse
import statistics
import time

import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from discor_platform.__main__ import config_dir
from discor_platform.agents.sac import SAC
from discor_platform.config.schema import DisCorConfig, SACConfig, register
from discor_platform.envs import make_env, make_mc_env, spec_of, time_limit
from discor_platform.evaluation.episodes import EpisodeEvaluator
from discor_platform.evaluation.monte_carlo import MonteCarloCheck
from discor_platform.lane import _mc_probe
from discor_platform.weighting.discor import DisCor


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--repeats", type=int, default=7)
    p.add_argument("--episodes", type=int, default=10)
    a = p.parse_args()
    torch.set_num_threads(1)
    register()
    with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
        env_cfg = compose("config", overrides=["env=pendulum"]).env
    make = lambda index=0: make_env(env_cfg, 0, train=False, index=index)  # noqa: E731
    spec = spec_of(env_cfg, make())
    device = torch.device("cpu")
    agent = SAC(OmegaConf.structured(SACConfig), spec, device)
    discor = DisCor(OmegaConf.structured(DisCorConfig), agent, device)
    plain = EpisodeEvaluator(make, spec, 0, a.episodes)
    check = MonteCarloCheck(lambda horizon: make_mc_env(env_cfg, 0, horizon), time_limit(env_cfg, spec), 0, a.episodes,
                            _mc_probe(agent, discor, device), 0.99, device)
    probed = EpisodeEvaluator(make, spec, 0, a.episodes, check)
    times = {"without": [], "with": []}
    for _ in range(a.repeats):
        for name, ev in (("without", plain), ("with", probed)):
            t0 = time.perf_counter()
            ev.evaluate(agent, 0)
            times[name].append(time.perf_counter() - t0)
    w, wo = statistics.median(times["with"]), statistics.median(times["without"])
    print(f"evaluation of {a.episodes} Pendulum episodes, median of {a.repeats}: without the check {wo * 1e3:.1f} ms, "
          f"with {w * 1e3:.1f} ms: {w / wo:.3f}x")


if __name__ == "__main__":
    main()
