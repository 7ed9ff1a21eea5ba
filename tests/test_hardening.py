"""Inputs that trained NaNs, hung or failed with a traceback: each refused in one line by the
CLI before anything is written (robustness survey, round 2)."""
import pytest

from conftest import cli

REFUSED = {
    "algo.actor_lr=inf": "algo.actor_lr=inf is not a finite number",
    "algo.critic_lr=1e400": "algo.critic_lr=inf is not a finite number",
    "algo.alpha_lr=inf": "algo.alpha_lr=inf is not a finite number",
    "algo.init_alpha=inf": "algo.init_alpha=inf is not a finite number",
    "algo.target_entropy=nan": "algo.target_entropy=nan is not a finite number",
    "env.reward_noise_std=inf": "env.reward_noise_std=inf is not a finite number",
    "seed=${oc.env:NOPE}": "seed=${oc.env:NOPE} does not resolve",
    "env.task=${oc.env:NOPE}": "env.task=${oc.env:NOPE} does not resolve",
    "algo=dqn env.action_type=discrete": "env=pendulum declares action_type=discrete but its action space is continuous",
}


@pytest.mark.parametrize("override", list(REFUSED))
def test_refused_in_one_line_before_anything_is_written(workdir, override):
    out = cli(["env=pendulum", "experiment=smoke", "trainer.total_steps=120", *override.split()], workdir, check=False)
    assert out.returncode != 0
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("discor_platform: error: ") and REFUSED[override] in lines[0], \
        out.stderr
    assert list(workdir.iterdir()) == []  # no run directory, no .hydra, no lock
