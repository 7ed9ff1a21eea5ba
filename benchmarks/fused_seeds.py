"""Seeds trained together (seeds=K) against single-seed runs: HalfCheetah-v5, SAC 256x256,
batch 256, one update per env step. The throughput of K sequential single runs is the
single run's env steps/s; the fused run's is K x its per-seed env steps/s. Run alternately
by this one command, medians of N repeats:

    python benchmarks/fused_seeds.py [--seeds 4] [--algo sac] [--precision fp32] [--repeats 3]
                                     [--groups 2]

--groups G also runs the K seeds as G parallel jobs of K/G fused seeds (the local_parallel
launcher: `-m hydra/launcher=local_parallel hydra.launcher.n_jobs=G 'seeds=[0,1],[2,3]'`),
each job on its share of the cores (one thread each on 2 cores); its throughput is the sum
of the jobs' env steps/s over the same log windows.

Figures go to stdout and benchmarks/out/fused_seeds_<algo>_<precision>_k<K>.json.
"""
from __future__ import annotations

import argparse
import csv
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
WARMUP = 1000


def _median_rate(train: Path, steps: int) -> float:
    """Median env steps/s over the log windows after the first post-warm-up one."""
    with open(train) as f:
        rows = [r for r in csv.DictReader(f) if int(r["step"]) > WARMUP + steps // 4]
    return statistics.median(float(r["env_steps_per_s"]) for r in rows)


def rate(algo: str, steps: int, seeds: int, precision: str, env: str, device: str = "cpu",
         replay_device: str = "auto") -> float:
    """Median env steps/s per seed over the log windows after the first post-warm-up one."""
    with tempfile.TemporaryDirectory() as cwd:
        args = _args(algo, steps, precision, env, device, replay_device) + ["hydra.run.dir=run"]
        if seeds > 1:
            args.append(f"seeds={seeds}")
        subprocess.run([sys.executable, "-m", "discor_platform", *args], cwd=cwd, check=True, capture_output=True)
        return _median_rate(next(Path(cwd, "run").rglob("train.csv")), steps)  # run/ or run/seed<s>/


def grouped_rate(algo: str, steps: int, seeds: int, groups: int, precision: str, env: str) -> float:
    """Env steps/s of all K seeds run as ``groups`` parallel jobs of K/groups fused seeds."""
    per = seeds // groups
    lists = ",".join("[" + ",".join(str(g * per + i) for i in range(per)) + "]" for g in range(groups))
    with tempfile.TemporaryDirectory() as cwd:
        args = ["-m", *_args(algo, steps, precision, env, "cpu", "auto"),
                "hydra/launcher=local_parallel", f"hydra.launcher.n_jobs={groups}", f"seeds={lists}"]
        subprocess.run([sys.executable, "-m", "discor_platform", *args], cwd=cwd, check=True, capture_output=True)
        trains = sorted(Path(cwd, "results", "runs").rglob("train.csv"))
        assert len(trains) == seeds, trains
        return sum(_median_rate(t, steps) for t in trains)


def _args(algo, steps, precision, env, device, replay_device) -> list:
    total = WARMUP + steps
    # DQN: algo=dqn's own optimiser and one update per step, as measured (env=cartpole's zoo
    # settings, conf/protocol/env_algo, would give Adam and one update per 2 steps)
    own = ["algo.optimizer=rmsprop", "algo.lr=2.5e-4", "algo.target_update_period=2000",
           "trainer.updates_per_step=1"] if "dqn" in algo else []
    return [f"env={env}", f"algo={algo}", "algo.hidden_sizes=[256,256]", "algo.batch_size=256", *own,
            f"precision={precision}", f"device={device}", f"replay_device={replay_device}",
            f"trainer.total_steps={total}", f"trainer.warmup_steps={WARMUP}",
            f"trainer.log_every={steps // 4}", f"trainer.eval_every={10 * total}", "trainer.eval_episodes=1",
            f"trainer.checkpoint_every={10 * total}", "trainer.progress_bar=false"]


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--seeds", type=int, default=4)
    p.add_argument("--algo", default="sac")
    p.add_argument("--env", default="halfcheetah")
    p.add_argument("--precision", default="fp32")
    p.add_argument("--steps", type=int, default=1200)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--device", default="cpu", help="cpu | cuda (the GPU measurement)")
    p.add_argument("--replay-device", default="auto", help="auto | host | device (auto: on the GPU when --device cuda)")
    p.add_argument("--groups", type=int, default=1, help="also run the seeds as this many parallel fused jobs")
    a = p.parse_args()
    if a.groups > 1 and (a.seeds % a.groups or a.device != "cpu"):
        p.error("--groups must divide --seeds, and is a CPU measurement")
    single, fused, grouped = [], [], []
    for rep in range(a.repeats):  # alternate, so drift on a shared machine hits both alike
        single.append(rate(a.algo, a.steps, 1, a.precision, a.env, a.device, a.replay_device))
        fused.append(a.seeds * rate(a.algo, a.steps, a.seeds, a.precision, a.env, a.device, a.replay_device))
        line = f"repeat {rep}: single {single[-1]:.1f} env steps/s, {a.seeds} seeds together {fused[-1]:.1f}"
        if a.groups > 1:
            grouped.append(grouped_rate(a.algo, a.steps, a.seeds, a.groups, a.precision, a.env))
            line += f", as {a.groups} parallel jobs {grouped[-1]:.1f}"
        print(line + " (all seeds)", flush=True)
    med_single, med_fused = statistics.median(single), statistics.median(fused)
    summary = {"algo": a.algo, "env": a.env, "precision": a.precision, "device": a.device,
               "replay_device": a.replay_device, "seeds": a.seeds,
               "repeats": a.repeats,
               "sequential_env_steps_per_s": med_single, "fused_env_steps_per_s": med_fused,
               "speedup": med_fused / med_single, "raw": {"single": single, "fused": fused}}
    if grouped:
        summary.update(groups=a.groups, grouped_env_steps_per_s=statistics.median(grouped),
                       grouped_speedup=statistics.median(grouped) / med_single)
        summary["raw"]["grouped"] = grouped
    print(json.dumps({k: (round(v, 3) if isinstance(v, float) else v) for k, v in summary.items() if k != "raw"}))
    out = HERE / "out"
    out.mkdir(exist_ok=True)
    (out / f"fused_seeds_{a.algo}_{a.precision}_{a.device}_k{a.seeds}.json").write_text(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
