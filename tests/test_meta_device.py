"""Every learning step runs on ``device="meta"`` tensors: tensors without storage, on a device
that is neither the CPU nor a GPU. A tensor made on the host anywhere inside an update (a
device mismatch on a GPU) and a read back to the host (``.item()``, ``.cpu()``, ``float()``: a
GPU sync) both fail here, on a machine without a GPU."""
import pytest
import torch
from hydra import compose, initialize_config_dir

from discor_platform.__main__ import config_dir
from discor_platform.agents import make_agent
from discor_platform.config.schema import register
from discor_platform.envs import EnvSpec
from discor_platform.weighting import learning_step, make_weighting, weight_stats

META = torch.device("meta")
B = 8


def _cfg(algo: str, env: str):
    register()
    with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
        return compose("config", overrides=[f"algo={algo}", f"env={env}", "algo.hidden_sizes=[16,16]"])


def _batch(spec: EnvSpec, K: int = 0):
    lead = (K, B) if K else (B,)
    obs = torch.zeros(*lead, *spec.obs_shape, device=META)
    action = torch.zeros(*lead, spec.action_dim, device=META) if spec.action_type == "continuous" else \
        torch.zeros(*lead, dtype=torch.int64, device=META)
    scalar = lambda v: torch.full(lead, v, device=META)  # noqa: E731
    return {"obs": obs, "action": action, "next_obs": obs.clone(), "reward": scalar(0.0),
            "terminated": scalar(0.0), "discount": scalar(0.99)}


SPECS = {"pendulum": EnvSpec((3,), "continuous", 1, None, None, ["pendulum"], False, 200),
         "cartpole": EnvSpec((4,), "discrete", 2, None, None, ["cartpole"], False, 500)}
CASES = [("sac", "pendulum"), ("discor_sac", "pendulum"), ("dqn", "cartpole"),
         ("discor_dqn", "cartpole")]


def _parts(algo, env):
    cfg = _cfg(algo, env)
    spec = SPECS[env]
    agent = make_agent(cfg.algo, spec, META, cfg.trainer)
    return cfg, spec, agent


def _step(agent, weighting, idx, batch):
    """OnlineLoop._learn's step for one seed: weights, the update, what the distribution observes."""
    return learning_step(weighting, agent, idx, batch)[0]


@pytest.mark.parametrize("algo,env", CASES)
def test_an_update_runs_on_meta_tensors(algo, env):
    cfg, spec, agent = _parts(algo, env)
    weighting = make_weighting(cfg.algo.weighting, agent, None, 1000, META)
    info = _step(agent, weighting, torch.arange(B, device=META), _batch(spec))
    info.update(weight_stats(torch.full((B,), 1.0 / B, device=META), info["td_error"]))
    assert {v.device.type for v in info.values() if isinstance(v, torch.Tensor)} == {"meta"}


@pytest.mark.parametrize("algo,env", [("sac", "pendulum"), ("discor_sac", "pendulum"), ("dqn", "cartpole"),
                                      ("discor_dqn", "cartpole")])
def test_a_fused_update_of_four_seeds_runs_on_meta_tensors(algo, env):
    K = 4
    parts = [_parts(algo, env) for _ in range(K)]
    cfg, spec = parts[0][0], parts[0][1]
    agents = [a for _, _, a in parts]
    weightings = [make_weighting(cfg.algo.weighting, a, None, 1000, META) for a in agents]
    fused = type(agents[0]).fuse(agents)
    fuse = getattr(type(weightings[0]), "fuse", None)
    batch = _batch(spec, K)
    if fuse:  # OnlineLoop._learn: a fused distribution (DisCor's) weighs all seeds at once
        info = _step(fused, fuse(weightings, fused), None, batch)
    else:  # else each seed's own, stacked
        idx = torch.arange(B, device=META)
        seed_batch = _batch(spec)
        info = fused.update(batch, torch.stack([w.weights(idx, seed_batch, a) for w, a in zip(weightings, agents)]))
    weight_stats(torch.full((K, B), 1.0 / B, device=META), info["td_error"])
    assert {v.device.type for v in info.values() if isinstance(v, torch.Tensor)} == {"meta"}
