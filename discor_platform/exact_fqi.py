"""Exact mode's loop (Fu et al.'s WeightedExactFQI, tabular.md section 5): every (s, a) of a
known MDP is fitted to its exact backup, so there is nothing to collect or replay. Step k:

  y_k <- T Q_k;  weights <- distribution(y_k);  Q_{k+1} <- fit(y_k, weights);
  observe (DisCor's Delta recursion);  evaluate;  log;  checkpoint

Logging, evaluation, checkpoints and stop signals are loop.py's, as in the online trainer."""
from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

from discor_platform.agents import make_agent
from discor_platform.envs import make_env, prepare_env, spec_of
from discor_platform.evaluation.tabular import TabularEvaluator
from discor_platform.loop import Loop
from discor_platform.weighting.exact import make_exact_weighting
from discor_platform import streams


class ExactFQI(Loop):
    def advance(self) -> None:
        self.step += 1  # one FQI iteration
        target = self.agent.targets()
        weights = self.weighting.distribution(target)
        info, weights = self.agent.fit(target, weights, self.weighting.refit)
        info.update(self.weighting.observe(info))
        self.record_update(info, weights)


def build_exact(cfg: DictConfig, run_dir: Path, device, outputs, heartbeat=None):
    """(the loop, what must be closed) for exact mode; ``outputs()`` (lane.py) makes the
    checkpointer, CSV logs and sinks that every loop has."""
    prepare_env(cfg.env, cfg.seed, run_dir)
    probe = make_env(cfg.env, cfg.seed, train=False)
    spec, mdp = spec_of(cfg.env, probe), probe.unwrapped.mdp
    agent = make_agent(cfg.algo, spec, device, cfg.trainer, mdp, cfg.precision, cfg.compile)
    weighting = make_exact_weighting(cfg.algo.weighting, agent, mdp, device)
    evaluator = TabularEvaluator.of_run(cfg, mdp, spec.tasks[0], agent.temperature, weighting.error_estimate,
                                        weighting.weights_tv_oracle)
    checkpointer, eval_log, train_log, sinks = outputs()
    loop = ExactFQI(cfg, agent, weighting, evaluator, checkpointer, eval_log, train_log,
                    streams.generator(cfg.seed, streams.LEARNER_STREAM), sinks, device, heartbeat)
    return loop, [s.close for s in sinks] + [probe.close]
