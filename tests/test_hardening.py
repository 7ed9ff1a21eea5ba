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
    # ran uniform and recorded per: the name must be the group's
    "algo.weighting.name=per": "algo.weighting.name=per but algo/weighting=uniform's settings are loaded",
    "algo.name=dqn": "algo.name=dqn but algo=sac's settings are loaded",
}


@pytest.mark.parametrize("override", list(REFUSED))
def test_refused_in_one_line_before_anything_is_written(workdir, override):
    out = cli(["env=pendulum", "experiment=smoke", "trainer.total_steps=120", *override.split()], workdir, check=False)
    assert out.returncode != 0
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("discor_platform: error: ") and REFUSED[override] in lines[0], \
        out.stderr
    assert list(workdir.iterdir()) == []  # no run directory, no .hydra, no lock


def test_a_run_that_diverges_stops_as_diverged_and_the_report_lists_it(workdir):
    import json

    from conftest import run_dirs

    args = ["env=pendulum", "algo=sac", "experiment=smoke", "trainer.progress_bar=false", "threads=1",
            "algo.critic_lr=1e30"]  # finite, and the critics blow up within the first log window
    out = cli(args, workdir, check=False)
    assert out.returncode == 1
    said = [line for line in out.stderr.splitlines() if "diverged" in line]
    assert len(said) == 1 and "diverged at step 100: " in said[0] and "is not finite" in said[0], out.stderr
    (run,) = run_dirs(workdir)
    info = json.loads((run / "run.json").read_text())
    assert info["status"] == "diverged" and info["diverged"]["step"] == 100 and info["diverged"]["quantity"]
    again = cli(args, workdir)  # deterministic: it would diverge again, so nothing to do
    assert "run diverged at step 100" in again.stdout and "nothing to do" in again.stdout
    report = cli_report([str(workdir / "results" / "runs"), "--out", str(workdir / "report")])
    assert "1 diverged" in report.stdout
    assert 'id="diverged"' in (workdir / "report" / "index.html").read_text()


def cli_report(args):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "discor_platform.report", *args], capture_output=True, text=True,
                          check=True, timeout=300)


def test_a_config_string_with_mathtext_is_a_plain_label_and_the_report_is_whole(tmp_path):
    import yaml

    from conftest import make_run

    plain = make_run(tmp_path / "runs", seed=0)
    odd = make_run(tmp_path / "runs", seed=1, lr=1e-3)
    for run, task in ((plain, "reach"), (odd, r"$\notacommand{x}$")):
        cfg = yaml.safe_load((run / ".hydra" / "config.yaml").read_text())
        cfg["env"]["task"] = task
        (run / ".hydra" / "config.yaml").write_text(yaml.safe_dump(cfg))
    out = cli_report([str(tmp_path / "runs"), "--out", str(tmp_path / "report")])
    assert "2 runs" in out.stdout and "Traceback" not in out.stderr
    index = (tmp_path / "report" / "index.html").read_text()
    assert r"$\notacommand{x}$" in index  # the name as it is, escaped for HTML (nothing to escape here)
