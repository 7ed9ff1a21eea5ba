"""Seeds trained together, from the command line (seeds=K writes ordinary single-run directories, a
killed group resumes exactly, bad seeds are refused before any compute) and in the fused agent's
compiled losses and acting, each against the single-seed route."""
import json
import random
import time

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from conftest import TINY, cli, run_dirs
from conftest import _assert_same_tree, _final, _start, _train_rows, _wait_for_checkpoint
from discor_platform.agents.sac import SAC
from discor_platform.config.schema import SACConfig
from test_fused_seeds import CPU, SPEC, _Noise, _agents, _batch


SEEDS_ARGS = TINY + ["algo=discor_sac", "trainer.total_steps=900", "trainer.eval_every=300",
                     "trainer.checkpoint_every=100", "trainer.warmup_steps=100", "trainer.eval_episodes=2",
                     "env.num_envs=2", "algo.weighting.uniform_warmup_updates=50", "seeds=2", "seed=11"]


def killed_pair_resumes_exactly(tmp_path, args, names, network):
    """Run ``args`` (two seeds together) uninterrupted and SIGKILLed after a checkpoint then
    re-run: every seed's logs and state must match; the two seeds' ``network`` must differ."""
    ref_cwd, cwd = tmp_path / "ref", tmp_path / "killed"
    ref_cwd.mkdir(), cwd.mkdir()
    ref_proc = _start(ref_cwd, args)  # beside the killed run, one thread each
    proc = _start(cwd, args)
    _wait_for_checkpoint(cwd, proc)
    time.sleep(random.uniform(0.0, 1.5))
    assert proc.poll() is None, "the run ended before the kill: make it longer"
    proc.kill()
    proc.communicate()
    out = cli(args, cwd).stdout
    assert out.count("resuming") == 2, out
    _, err = ref_proc.communicate(timeout=600)
    assert ref_proc.returncode == 0, err[-3000:]
    refs, runs = run_dirs(ref_cwd), run_dirs(cwd)
    assert [r.name for r in runs] == names == [r.name for r in refs]
    for ref, run in zip(refs, runs):
        assert (run / "eval.csv").read_text() == (ref / "eval.csv").read_text()
        assert _train_rows(run) == _train_rows(ref)
        state, ref_state = _final(run)[1], _final(ref)[1]
        for key in ("agent", "weighting", "replay"):
            _assert_same_tree(state[key], ref_state[key], key)
    a, b = (_final(r)[1]["agent"][network] for r in runs)
    assert not all(torch.equal(a[k], b[k]) for k in a), "the two seeds are different runs"


def test_seeds_killed_at_a_random_point_resume_exactly(tmp_path):
    """Two seeds together, SIGKILLed after a checkpoint and re-run, end as an uninterrupted
    pair: every seed's logs and state, DisCor's fused error models and temperatures included."""
    killed_pair_resumes_exactly(tmp_path, SEEDS_ARGS, ["seed11", "seed12"], "actor")


def test_a_seed_of_a_group_is_an_ordinary_run(tmp_path):
    args = TINY + ["trainer.total_steps=300", "seeds=[4,9]"]
    cli(args, tmp_path)
    runs = run_dirs(tmp_path)
    assert [r.name for r in runs] == ["seed4", "seed9"]
    # and no directory of a seed the group does not train (Hydra's files go to seed4's)
    assert sorted(p.name for p in runs[0].parent.iterdir()) == ["seed4", "seed9"]
    for run, seed in zip(runs, (4, 9)):
        info = json.loads((run / "run.json").read_text())
        assert info["status"] == "finished" and info["seed"] == seed
        saved = (run / ".hydra" / "config.yaml").read_text()
        assert f"seed: {seed}\n" in saved and "seeds: 0\n" in saved
        assert f"seed={seed}" in (run / ".hydra" / "overrides.yaml").read_text()
    # the single-seed command of seed 9 finds its run, finished
    assert "already finished, nothing to do" in cli(TINY + ["trainer.total_steps=300", "seed=9"], tmp_path).stdout
    assert "seeds=4  (seeds 0-3 in one process)" in cli(["--help"], tmp_path).stdout


def test_seeds_at_different_steps_are_refused_and_nothing_is_written(tmp_path):
    base = TINY + ["trainer.total_steps=2000", "trainer.checkpoint_every=100"]
    proc = _start(tmp_path, base + ["seed=0"])
    _wait_for_checkpoint(tmp_path, proc)
    proc.kill()
    proc.communicate()
    (seed0,) = run_dirs(tmp_path)
    before = {p: p.stat().st_mtime_ns for p in seed0.rglob("*") if p.is_file()}
    res = cli(base + ["seeds=2"], tmp_path, check=False)
    assert res.returncode == 2 and "different steps (seed 0: " in res.stderr and "seed 1: none" in res.stderr
    assert "Traceback" not in res.stderr
    assert run_dirs(tmp_path) == [seed0] and not (seed0.parent / "seed1").exists()
    assert before == {p: p.stat().st_mtime_ns for p in seed0.rglob("*") if p.is_file() and p in before}


@pytest.mark.parametrize("override, message", [
    (["algo=fqi", "env=grid16randomobs", "trainer=exact", "seeds=2"], "algo=fqi runs one seed per process"),
    (["seeds=[1,1]"], "repeats a seed"),
    (["seeds=-1"], "seeds must be >= 0"),
    (["seeds=two"], "give a count"),
])
def test_bad_seeds_are_refused_before_any_compute(tmp_path, override, message):
    res = cli(TINY + override, tmp_path, check=False)
    assert res.returncode == 2 and message in res.stderr, res.stderr
    assert "Traceback" not in res.stderr and not run_dirs(tmp_path)


def test_compiled_loss_passes_equal_the_eager_ones():
    """compile=true changes kernels, not values: the critic and actor losses and their
    gradients through torch.compile match the eager functions (the noise-free parts)."""
    torch.manual_seed(0)
    cfg = OmegaConf.structured(SACConfig(hidden_sizes=[16, 16]))
    agent = SAC(cfg, SPEC, CPU, compile_=True)
    b = _batch(np.random.default_rng(2))
    with torch.no_grad():
        pi, logp = agent._policy_forward_eager(torch.cat([b["obs"], b["next_obs"]]))
    args = (b["obs"], b["action"], b["next_obs"], pi[32:], logp[32:], b["reward"], b["terminated"], b["discount"],
            torch.full((32,), 1 / 32), torch.tensor(0.2))
    results = []
    for fn in (agent._critic_forward_eager, agent._critic_forward):
        agent.critic_opt.zero_grad()
        loss, q, target = fn(*args)
        loss.sum().backward()
        results.append((loss.detach(), target, agent.critic_opt.flat.grad.clone()))
    for eager, compiled in zip(*results):
        np.testing.assert_allclose(compiled.numpy(), eager.numpy(), rtol=1e-4, atol=1e-6)
    a = (b["obs"], pi[:32], logp[:32], torch.tensor(0.2))
    np.testing.assert_allclose(agent._actor_forward(*a).detach().numpy(),
                               agent._actor_forward_eager(*a).detach().numpy(), rtol=1e-5)


# ---- acting: one stacked policy forward for all seeds ------------------------------------
def test_fused_acting_equals_each_seeds_own_policy(monkeypatch):
    """K seeds act in one forward on their stacked observations: the deterministic actions
    are each seed's tanh(mean), and for given noise the stochastic ones each seed's sample."""
    K, n = 3, 2
    singles = _agents(K)
    fused = SAC.fuse(singles)
    obs = np.random.default_rng(3).normal(size=(K, n, 5)).astype(np.float32)
    together = fused.act(obs, deterministic=True)
    assert together.shape == (K, n, 2)
    for k in range(K):
        np.testing.assert_allclose(together[k], singles[k].act(obs[k], deterministic=True), rtol=1e-5, atol=1e-6)
    noise = _Noise(monkeypatch)
    eps = torch.randn(K, n, 2)
    noise.queue = [eps]
    together = fused.act(obs, deterministic=False)
    for k in range(K):
        noise.queue = [eps[k]]
        alone = singles[k].act(obs[k], deterministic=False)
        np.testing.assert_allclose(together[k], alone, rtol=1e-5, atol=1e-6)
        mean, log_std = singles[k].actor(torch.as_tensor(obs[k]))  # by hand: tanh(mu + sigma eps)
        np.testing.assert_allclose(alone, torch.tanh(mean + log_std.exp() * eps[k]).detach().numpy(), rtol=1e-5)


def test_a_seed_view_returns_the_planned_actions_only_for_their_observations():
    from discor_platform.online_loop import SeedView

    calls = []

    class Single:
        def act(self, obs, deterministic, step=0):
            calls.append(deterministic)
            return "own"

    view = SeedView(None, 0, Single())
    obs, other = np.zeros((1, 5)), np.zeros((1, 5))
    view.plan(obs, "planned")
    assert view.act(obs, False, 7) == "planned" and calls == []
    assert view.act(obs, False, 8) == "own"          # a plan is used once
    view.plan(obs, "planned")
    assert view.act(other, False, 9) == "own"        # not the observations it was planned for
    view.plan(obs, "planned")
    assert view.act(obs, True, 9) == "own"           # evaluation acts greedily, on its own
    assert calls == [False, False, True]
