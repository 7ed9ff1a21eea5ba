"""The survey's bad inputs: each command must exit non-zero with one error line and no traceback,
before any compute, leaving its working directory empty and a foreign directory untouched."""
from __future__ import annotations

import tempfile
import time
from pathlib import Path

from robustness_common import TINY, _cli

# (kind, overrides): every one is a mistake a user can make; {file} and {foreign} are paths
# the survey makes (an existing file, a directory that is not a run directory).
BAD_INPUTS = [
    ("unknown option", ["algo=sacc"]), ("unknown option", ["env=halfcheeta"]),
    ("unknown option", ["experiment=nope"]), ("unknown option", ["algo/weighting=prio"]),
    ("unknown option", ["trainer=fast"]), ("unknown option", ["logger=tensorboard"]),
    ("unknown option", ["hydra/launcher=kubernetes"]), ("unknown option", ["+debug=nope"]),
    ("unknown option", ["-m", "algo=sac,sacc"]), ("unknown option", ["-m", "env=pendulum,pendulumm"]),
    ("unknown key", ["trainer.total_step=5"]), ("unknown key", ["algo.lrr=1"]), ("unknown key", ["+foo=1"]),
    ("unknown key", ["env.seedd=1"]), ("unknown key", ["algo=discor_sac", "algo.weighting.tau_int=1"]),
    ("unknown key", ["+trainer.x=1"]), ("unknown key", ["logger.wandb_modes=offline"]),
    ("unknown key", ["seedz=3"]),
    ("type", ["trainer.total_steps=abc"]), ("type", ["seed=abc"]), ("type", ["algo.batch_size=1.5"]),
    ("type", ["algo.gamma=high"]), ("type", ["trainer.eval_every=[1]"]), ("type", ["threads=two"]),
    ("type", ["algo.hidden_sizes=abc"]), ("type", ["compile=maybe"]), ("type", ["deterministic=maybe"]),
    ("type", ["env.num_envs=1.5"]),
    ("range", ["trainer.total_steps=-5"]), ("range", ["algo.gamma=1.5"]), ("range", ["algo.gamma=-0.1"]),
    ("range", ["algo.batch_size=0"]), ("range", ["algo.actor_lr=-1"]), ("range", ["algo.target_update_rate=2"]),
    ("range", ["trainer.eval_every=0"]), ("range", ["trainer.eval_episodes=0"]),
    ("range", ["trainer.checkpoint_every=0"]), ("range", ["trainer.keep_checkpoints=0"]),
    ("range", ["trainer.log_every=0"]), ("range", ["env.num_envs=0"]), ("range", ["env.reward_noise_std=-1"]),
    ("range", ["algo.replay_size=0"]), ("range", ["algo.n_step=0"]), ("range", ["threads=-1"]),
    ("range", ["trainer.warmup_steps=-1"]), ("range", ["trainer.updates_per_step=-1"]),
    ("range", ["algo=per_sac", "algo.weighting.alpha=-1"]), ("range", ["algo=per_sac", "algo.weighting.beta0=2"]),
    ("range", ["algo=per_sac", "algo.weighting.eps=0"]), ("range", ["algo=discor_sac", "algo.weighting.tau_init=0"]),
    ("range", ["algo=discor_sac", "algo.weighting.tau_rate=2"]),
    ("choice", ["algo=discor_sac", "algo.weighting.output=exp"]),
    ("choice", ["algo=discor_sac", "algo.weighting.next_actions=both"]),
    ("choice", ["precision=fp16"]), ("choice", ["replay_device=gpu"]),
    ("choice", ["logger=wandb", "logger.wandb_mode=bogus"]),
    ("incompatible", ["env=pendulum", "algo=dqn"]), ("incompatible", ["env=cartpole", "algo=sac"]),
    ("incompatible", ["env=pendulum", "algo=fqi"]), ("incompatible", ["env=cliffwalk", "algo=fqi"]),
    ("incompatible", ["algo=sac", "algo/weighting=onpolicy"]),
    ("incompatible", ["algo=sac", "algo/weighting=discor_oracle"]),
    ("incompatible", ["env=mt10", "algo=dqn"]),
    ("incompatible", ["env=cliffwalk", "algo=fqi", "trainer=exact", "seeds=2"]),
    ("incompatible", ["env=cliffwalk", "algo=dqn", "trainer=exact"]),
    ("device", ["device=tpu"]), ("device", ["device=cuda"]), ("device", ["device=cuda:5"]), ("device", ["device=mps"]),
    ("seed", ["seed=-1"]), ("seed", ["seeds=-2"]), ("seed", ["seeds=[-1,2]"]), ("seed", ["seeds=[1,1]"]),
    ("seed", ["seeds=[a]"]), ("seed", ["seeds=abc"]),
    ("path", ["hydra.run.dir={file}"]), ("path", ["hydra.run.dir=/proc/discor_run"]),
    ("path", ["hydra.run.dir={foreign}"]), ("path", ["hydra.run.dir={file}/below"]),
    ("path", ["-m", "hydra.sweep.dir={file}"]),
    # round 2 (issue 33), and cases of the same kinds held back to check the fixes are general
    ("non-finite", ["algo.actor_lr=inf"]), ("non-finite", ["algo.critic_lr=1e400"]),
    ("non-finite", ["algo.alpha_lr=inf"]), ("non-finite", ["algo.init_alpha=inf"]),
    ("non-finite", ["algo.target_entropy=nan"]), ("non-finite", ["env.reward_noise_std=inf"]),
    ("non-finite", ["algo=per_sac", "algo.weighting.beta0=nan"]), ("non-finite", ["trainer.updates_per_step=inf"]),
    ("unresolved", ["seed=${{oc.env:NOPE}}"]), ("unresolved", ["env.task=${{oc.env:NOPE}}"]),
    ("unresolved", ["algo.actor_lr=${{algo.nope}}"]),
    ("name", ["algo.weighting.name=per"]), ("name", ["algo.name=dqn"]),
    ("name", ["algo=discor_sac", "algo.weighting.name=uniform"]),
    ("action space", ["env=pendulum", "algo=dqn", "env.action_type=discrete"]),
    ("action space", ["env=cartpole", "algo=sac", "env.action_type=continuous"]),
    ("overflow", ["seed=18446744073709551616"]), ("overflow", ["threads=99999999999999999999"]),
    ("overflow", ["threads=5000"]), ("overflow", ["seed=9223372036854775807", "seeds=2"]),
    ("overflow", ["env.max_episode_steps=100000000000000000000"]),
    ("overflow", ["trainer.eval_every=100000000000000000000"]),
    ("memory", ["algo.replay_size=1000000000000"]), ("memory", ["algo.hidden_sizes=[100000000000]"]),
    ("memory", ["algo.hidden_sizes=[100000,100000,100000]"]), ("memory", ["seeds=4", "algo.replay_size=100000000000"]),
    ("wandb", ["logger=wandb", "logger.wandb_project=" + "p" * 300]),
    ("wandb", ["logger=wandb", "logger.wandb_project=a/b"]), ("wandb", ["logger=wandb", "logger.wandb_entity=a#b"]),
    ("bounds", ["algo.log_std_min=3"]),
    ("bounds", ["env=cartpole", "algo=dqn", "algo.eps_start=0.1", "algo.eps_end=0.5"]),
    ("bounds", ["env=cartpole", "algo=dqn", "algo.rms_decay=1"]),
    ("bounds", ["env=grid16onehot", "algo=fqi", "trainer=exact", "algo.min_project_steps=50",
                "algo.max_project_steps=20"]),
    ("sweep product", ["-m", "algo.batch_size=32,300", "algo.replay_size=1000000,100"]),
    ("sweep product", ["-m", "algo=sac,discor_sac", "algo.weighting.tau_init=1,0"]),
    ("sweep product", ["-m", "env=pendulum,cartpole", "algo=sac,dqn"]),
]


def bad_inputs():
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "a_file").write_text("not a directory\n")
        foreign = tmp / "foreign"
        foreign.mkdir()
        (foreign / "thesis.tex").write_text("mine\n")
        for i, (kind, args) in enumerate(BAD_INPUTS):
            cwd = tmp / f"case{i}"
            cwd.mkdir()
            args = [a.format(file=tmp / "a_file", foreign=foreign) for a in TINY + args]
            t0 = time.time()
            out = _cli(args, cwd)
            lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
            left = sorted(p.name for p in cwd.iterdir())
            problems = []
            if out.returncode == 0:
                problems.append("accepted")
            if "Traceback" in out.stderr + out.stdout:
                problems.append("traceback")
            if len(lines) != 1:
                problems.append(f"{len(lines)} stderr lines")
            if left:
                problems.append(f"wrote {left}")
            if foreign.joinpath("thesis.tex").read_text() != "mine\n" or len(list(foreign.iterdir())) != 1:
                problems.append("touched the foreign directory")
            rows.append((kind, " ".join(args[len(TINY):]), problems, lines[-1] if lines else "", time.time() - t0))
    return rows

