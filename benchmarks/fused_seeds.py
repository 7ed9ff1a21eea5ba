"""Seeds trained together (seeds=K) against single-seed runs: HalfCheetah-v5, SAC 256x256,
batch 256, one update per env step. The throughput of K sequential single runs is the
single run's env steps/s; the fused run's is K x its per-seed env steps/s. Run alternately
by this one command, medians of N repeats:

    python benchmarks/fused_seeds.py [--seeds 4] [--algo sac] [--precision fp32] [--repeats 3]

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


def rate(algo: str, steps: int, seeds: int, precision: str, env: str, device: str = "cpu",
         replay_device: str = "auto") -> float:
    """Median env steps/s per seed over the log windows after the first post-warm-up one."""
    with tempfile.TemporaryDirectory() as cwd:
        total = WARMUP + steps
        args = [f"env={env}", f"algo={algo}", "algo.hidden_sizes=[256,256]", "algo.batch_size=256",
                f"precision={precision}", f"device={device}", f"replay_device={replay_device}",
                f"trainer.total_steps={total}", f"trainer.warmup_steps={WARMUP}",
                f"trainer.log_every={steps // 4}", f"trainer.eval_every={10 * total}", "trainer.eval_episodes=1",
                f"trainer.checkpoint_every={10 * total}", "trainer.progress_bar=false", "hydra.run.dir=run"]
        if seeds > 1:
            args.append(f"seeds={seeds}")
        subprocess.run([sys.executable, "-m", "discor_platform", *args], cwd=cwd, check=True, capture_output=True)
        train = next(Path(cwd, "run").rglob("train.csv"))  # run/ or run/seed<s>/
        with open(train) as f:
            rows = [r for r in csv.DictReader(f) if int(r["step"]) > WARMUP + steps // 4]
        return statistics.median(float(r["env_steps_per_s"]) for r in rows)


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
    a = p.parse_args()
    single, fused = [], []
    for rep in range(a.repeats):  # alternate, so drift on a shared machine hits both alike
        single.append(rate(a.algo, a.steps, 1, a.precision, a.env, a.device, a.replay_device))
        fused.append(a.seeds * rate(a.algo, a.steps, a.seeds, a.precision, a.env, a.device, a.replay_device))
        print(f"repeat {rep}: single {single[-1]:.1f} env steps/s, {a.seeds} seeds together {fused[-1]:.1f} "
              f"(all seeds)", flush=True)
    med_single, med_fused = statistics.median(single), statistics.median(fused)
    summary = {"algo": a.algo, "env": a.env, "precision": a.precision, "device": a.device,
               "replay_device": a.replay_device, "seeds": a.seeds,
               "repeats": a.repeats,
               "sequential_env_steps_per_s": med_single, "fused_env_steps_per_s": med_fused,
               "speedup": med_fused / med_single, "raw": {"single": single, "fused": fused}}
    print(json.dumps({k: (round(v, 3) if isinstance(v, float) else v) for k, v in summary.items() if k != "raw"}))
    out = HERE / "out"
    out.mkdir(exist_ok=True)
    (out / f"fused_seeds_{a.algo}_{a.precision}_{a.device}_k{a.seeds}.json").write_text(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
