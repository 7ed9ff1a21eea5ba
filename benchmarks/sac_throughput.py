"""SAC training throughput on HalfCheetah-v5 (256x256, batch 256, one update per env step):
discor_platform vs Stable-Baselines3, run alternately by this one command, medians of N.

    python benchmarks/sac_throughput.py [--steps 2000] [--repeats 3] [--precision bf16] [--compile]

Both measure only the learning phase (after the warm-up of random actions) and include
environment collection. Figures go to stdout and benchmarks/out/sac_throughput.json.
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
WARMUP = 1000


def ours(steps: int, extra=()) -> dict:
    with tempfile.TemporaryDirectory() as cwd:
        total = WARMUP + steps
        args = ["env=halfcheetah", "algo=sac", "algo.hidden_sizes=[256,256]", "algo.batch_size=256",
                f"trainer.total_steps={total}", f"trainer.warmup_steps={WARMUP}", f"trainer.log_every={steps // 4}",
                f"trainer.eval_every={10 * total}", "trainer.eval_episodes=1", f"trainer.checkpoint_every={10 * total}",
                "trainer.progress_bar=false", "hydra.run.dir=run", *extra]
        subprocess.run([sys.executable, "-m", "discor_platform", *args], cwd=cwd, check=True, capture_output=True)
        with open(Path(cwd, "run", "train.csv")) as f:
            rows = [r for r in csv.DictReader(f) if int(r["step"]) > WARMUP + steps // 4]
        # windows after the first post-warm-up one (which includes the warm-up's tail)
        return {"updates_per_s": statistics.median(float(r["updates_per_s"]) for r in rows),
                "env_steps_per_s": statistics.median(float(r["env_steps_per_s"]) for r in rows),
                "torch_threads": statistics.median(int(r["torch_threads"]) for r in rows)}


def sb3(steps: int) -> dict:
    import gymnasium as gym
    from stable_baselines3 import SAC
    from stable_baselines3.common.callbacks import BaseCallback

    class Clock(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps == WARMUP + steps // 4:
                self.t0 = time.perf_counter()
            return True

    clock = Clock()
    model = SAC("MlpPolicy", gym.make("HalfCheetah-v5"), policy_kwargs={"net_arch": [256, 256]}, batch_size=256,
                learning_starts=WARMUP, train_freq=1, gradient_steps=1, buffer_size=1_000_000, seed=0, device="cpu")
    model.learn(total_timesteps=WARMUP + steps, callback=clock)
    rate = (steps - steps // 4) / (time.perf_counter() - clock.t0)
    return {"updates_per_s": rate, "env_steps_per_s": rate}


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--only", choices=["ours", "sb3"])
    p.add_argument("--precision", default="fp32", help="ours: fp32 | bf16")
    p.add_argument("--compile", action="store_true", help="ours: torch.compile the update")
    a = p.parse_args()
    extra = [f"precision={a.precision}"] + (["compile=true"] if a.compile else [])
    if a.only:
        print(json.dumps(ours(a.steps, extra) if a.only == "ours" else sb3(a.steps)))
        return
    results = {"ours": [], "sb3": []}
    for rep in range(a.repeats):
        for name in results:  # alternate, so drift on a shared machine hits both alike
            out = subprocess.run([sys.executable, __file__, "--only", name, "--steps", str(a.steps),
                                  "--precision", a.precision, *(["--compile"] if a.compile else [])],
                                 check=True, capture_output=True, text=True).stdout
            results[name].append(json.loads(out.strip().splitlines()[-1]))
            print(f"repeat {rep} {name}: {results[name][-1]}", flush=True)
    med = {n: {k: statistics.median(r[k] for r in rs) for k in rs[0]} for n, rs in results.items()}
    ratio = med["ours"]["env_steps_per_s"] / med["sb3"]["env_steps_per_s"]
    summary = {"medians": med, "ratio_env_steps_per_s": ratio, "repeats": a.repeats, "steps": a.steps, "ours": extra,
               "torch_threads": os.environ.get("OMP_NUM_THREADS", "default"), "raw": results}
    print(json.dumps({"medians": med, "ratio_ours_over_sb3": round(ratio, 3)}, indent=2))
    out = HERE / "out"
    out.mkdir(exist_ok=True)
    tag = a.precision + ("_compile" if a.compile else "")
    (out / f"sac_throughput_{tag}.json").write_text(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
