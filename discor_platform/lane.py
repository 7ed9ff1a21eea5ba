"""One seed's training parts, built from its configuration: seeding, environments, agent,
replay, weighting, evaluator, logs and checkpointer, handed over as a Lane (its loop and
what must be closed; exact mode's parts are exact_fqi.py's). A single run and each seed of
a fused group build theirs here."""
from __future__ import annotations

import random
import sys
import uuid
from pathlib import Path

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf

from discor_platform.agents import make_agent
from discor_platform.checkpoint import Checkpointer
from discor_platform.config.validate import device_replay_unsupported
from discor_platform.device import resolve as resolve_device, set_cublas_config
from discor_platform.envs import make_env, make_mc_env, make_train_vector, obs_dtype, prepare_env, spec_of, time_limit
from discor_platform.evaluation.episodes import EpisodeEvaluator
from discor_platform.evaluation.monte_carlo import MonteCarloCheck
from discor_platform.evaluation.tabular import TabularEvaluator
from discor_platform.exact_fqi import build_exact
from discor_platform.logging.csv_sink import CSVSink
from discor_platform.logging.metadata import RunInfo, now
from discor_platform.replay.device import DeviceReplay
from discor_platform.replay.device_frames import DeviceFrameReplay
from discor_platform.replay.frames import FrameReplay
from discor_platform.replay.nstep import NStepAdder
from discor_platform.replay.ring import ReplayBuffer
from discor_platform.sources.online import OnlineSource
from discor_platform.trainer import Trainer
from discor_platform.weighting import make_weighting
from discor_platform import streams


def _seed_everything(cfg, n_threads: int) -> None:
    random.seed(cfg.seed)
    np.random.seed(cfg.seed % 2**32)
    torch.manual_seed(cfg.seed)
    if n_threads:
        torch.set_num_threads(n_threads)
    set_determinism(bool(cfg.deterministic), compiled=bool(cfg.compile), device=str(cfg.device))


def set_determinism(deterministic: bool, compiled: bool = False, device: str = "auto") -> None:
    """torch's deterministic algorithms (config ``deterministic``), as every run sets them."""
    set_cublas_config(deterministic, device=device)  # before any cuBLAS call of the run
    if compiled or "torch._inductor.config" in sys.modules:
        torch.use_deterministic_algorithms(deterministic)  # Inductor's kernels follow the flag too
    else:
        # The same flag without Inductor's: torch.use_deterministic_algorithms imports Inductor
        # and Dynamo for it (~1 s of every run's start), which eager runs never use.
        torch._C._set_deterministic_algorithms(deterministic, warn_only=False)
    # Deterministic mode also fills every new tensor with NaN, to make reads of uninitialised
    # memory reproducible: one extra pass over each intermediate (5-15% of an update here).
    # Nothing here reads memory it did not write, so the results are the same without it.
    torch.utils.deterministic.fill_uninitialized_memory = False


def _replay_on_device(cfg, device: torch.device, replay) -> bool:
    """replay_device: device, or auto on a CUDA learner when the run's replay can move there.
    auto leaves Atari's frame replay on the host: its device copy takes as much GPU memory as
    the frames (~7 GB per 1M transitions), so that is asked for with replay_device=device."""
    if cfg.replay_device == "auto":
        return device.type == "cuda" and device_replay_unsupported(cfg) is None and not isinstance(replay, FrameReplay)
    return cfg.replay_device == "device"


def _make_replay(algo, spec, dtype):
    action_shape = () if spec.action_type == "discrete" else (spec.action_dim,)
    action_dtype = np.int64 if spec.action_type == "discrete" else np.float32
    if dtype == np.uint8 and len(spec.obs_shape) == 3:  # stacked frames: each frame stored once
        return FrameReplay(algo.replay_size, spec.obs_shape, action_shape, action_dtype, algo.frame_slack)
    return ReplayBuffer(algo.replay_size, spec.obs_shape, action_shape, action_dtype, dtype,
                        n_tasks=spec.num_tasks, task_balanced=algo.task_balanced)


class Lane:
    """One run's parts, built as a single run builds them: its loop (``trainer``: the online
    Trainer or exact_fqi.ExactFQI) and what must be closed."""

    def __init__(self, run_dir: Path, info: RunInfo, trainer, closers):
        self.run_dir, self.info, self.trainer, self.closers = run_dir, info, trainer, closers

    def restore(self, restored) -> None:
        """Load a checkpoint (step, state), or start over without rows of a lost attempt."""
        t = self.trainer
        if restored is not None:
            step, state = restored
            t.eval_log.truncate_after(step)
            # A checkpoint with a pending window was followed by that window's partial row
            # (a stop signal): drop it too, the resumed run logs the whole window.
            pending = bool(state.get("metrics")) or bool(state.get("episodes_finished"))
            t.train_log.truncate_after(step - 1 if pending else step)
            t.load_state_dict(state)
            print(f"discor_platform: resuming {self.run_dir} from step {step}")
        else:  # a kill before the first checkpoint
            t.eval_log.truncate_after(-1)
            t.train_log.truncate_after(-1)

    def close(self) -> None:
        for close in self.closers:
            close()

    def finished(self) -> None:
        t = self.trainer
        self.info.update(status="finished", end_time=now(), step=t.step, updates=t.updates)
        print(f"discor_platform: finished {self.run_dir} (step {t.step}, last eval return {t.last_eval_return:.2f})")


def build_lane(cfg: DictConfig, run_dir: Path, info: RunInfo, choices: dict, n_threads: int,
               wandb_reinit=None) -> Lane:
    _seed_everything(cfg, n_threads)  # before the networks: a run's initialisation is a function of its seed
    info.update(torch_threads=torch.get_num_threads())
    device = resolve_device(cfg.device)
    info.record_device(device)
    outputs = lambda: _outputs(cfg, run_dir, info, choices, wandb_reinit)  # noqa: E731
    heartbeat = lambda: info.update(heartbeat=now())  # noqa: E731 (run.json says the run is alive)
    if cfg.trainer.source == "exact":
        loop, closers = build_exact(cfg, run_dir, device, outputs, heartbeat)
    else:
        loop, closers = _build_online(cfg, run_dir, device, outputs, heartbeat)
    return Lane(run_dir, info, loop, closers)


def _build_online(cfg: DictConfig, run_dir: Path, device, outputs, heartbeat):
    prepare_env(cfg.env, cfg.seed, run_dir)
    envs = make_train_vector(cfg.env, cfg.seed)
    spec = spec_of(cfg.env, envs.envs[0])
    # a tabular MDP's exact model (sampled mode: envs/tabular.py's env holds it); no other suite has one
    mdp = envs.envs[0].unwrapped.mdp if cfg.env.suite == "tabular" else None
    agent = make_agent(cfg.algo, spec, device, cfg.trainer, mdp, cfg.precision, cfg.compile)
    rng = streams.generator(cfg.seed, streams.LEARNER_STREAM)
    replay = _make_replay(cfg.algo, spec, obs_dtype(envs.single_observation_space))
    if _replay_on_device(cfg, device, replay):
        mirror = DeviceFrameReplay if isinstance(replay, FrameReplay) else DeviceReplay
        replay = mirror(replay, device, streams.episode_seed(cfg.seed, streams.DEVICE_REPLAY_STREAM))
    source = OnlineSource(envs, spec, cfg.seed, rng, NStepAdder(cfg.algo.n_step, cfg.algo.gamma, envs.num_envs),
                          cfg.trainer.warmup_steps)
    weighting = make_weighting(cfg.algo.weighting, agent, replay, cfg.trainer.total_steps, device, mdp)
    eval_env = lambda index=0: make_env(cfg.env, cfg.seed, train=False, index=index)  # noqa: E731
    if mdp is not None:
        evaluator = TabularEvaluator.of_run(cfg, mdp, spec.tasks[0], agent.temperature, *_error_probes(weighting, mdp))
    else:
        mc_check = None
        if cfg.trainer.mc_value_error and len(spec.tasks) == 1:
            mc_check = MonteCarloCheck(lambda horizon: make_mc_env(cfg.env, cfg.seed, horizon),
                                       time_limit(cfg.env, spec), cfg.seed, cfg.trainer.eval_episodes,
                                       _mc_probe(agent, weighting, device), cfg.algo.gamma, device)
        evaluator = EpisodeEvaluator(eval_env, spec, cfg.seed, cfg.trainer.eval_episodes, mc_check)
    checkpointer, eval_log, train_log, sinks = outputs()
    trainer = Trainer(cfg, agent, weighting, replay, source, evaluator, checkpointer, eval_log, train_log, rng,
                      sinks, device, heartbeat)
    return trainer, [s.close for s in sinks] + [source.close, evaluator.close]


def _outputs(cfg: DictConfig, run_dir: Path, info: RunInfo, choices: dict, wandb_reinit):
    """What every loop writes to: checkpointer, eval.csv, train.csv and the extra sinks (wandb)."""
    checkpointer = Checkpointer(run_dir / "checkpoints", cfg.trainer.keep_checkpoints)
    eval_log, train_log = CSVSink(run_dir / "eval.csv"), CSVSink(run_dir / "train.csv")
    sinks = []
    if cfg.logger.wandb:
        from discor_platform.logging.wandb_sink import WandbSink

        run_id = info.data.get("wandb_run_id") or uuid.uuid4().hex[:12]
        info.update(wandb_run_id=run_id)
        name = "/".join(str(choices.get(k)) for k in ("env", "algo")) + f"/seed{cfg.seed}"
        config = OmegaConf.to_container(cfg, resolve=True, enum_to_str=True)
        sinks.append(WandbSink(cfg.logger, run_dir, run_id, config, name, reinit=wandb_reinit))
    return checkpointer, eval_log, train_log, sinks


def _error_probes(weighting, mdp):
    """(error_table, weights_tv) for the tabular evaluator in sampled mode: DisCor's Delta as
    a table over the MDP (its error network), else None."""
    if weighting.error_table is not None:
        return (lambda: weighting.error_table(mdp.features)), None
    return None, None


def _mc_probe(agent, weighting, device):
    """Q (and DisCor's Delta) at the (s, a) of the Monte-Carlo check's own episodes."""
    error_values = weighting.error_values

    def probe(obs: np.ndarray, actions: np.ndarray):
        obs_t = torch.as_tensor(obs if obs.dtype == np.uint8 else obs.astype(np.float32), device=device)
        act_t = torch.as_tensor(actions, device=device)
        with torch.no_grad():
            q = agent.critic_values(obs_t, act_t).double().cpu().numpy()
            delta = None if error_values is None else error_values(obs_t, act_t).double().cpu().numpy()
        return q, delta

    return probe
