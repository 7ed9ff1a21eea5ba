"""The GPU session's one prepared script (no GPU has been lent to a session yet, so it has
only been run here with --device cpu, where the sync check is skipped):

    python benchmarks/gpu_check.py [--device cuda] [--quick]

1. No host round-trip per update, checked by CUDA itself: for SAC, PER-SAC, DisCor-SAC and
   DQN, PER-DQN, DisCor-DQN (CartPole; Pong with the frame replay on the device), a few
   learning steps run under ``torch.cuda.set_sync_debug_mode("error")``, which raises on
   any operation that makes the host wait for the GPU (.item(), .cpu(), nonzero, ...).
2. The speed figures: ``update_speed.py --device <d>`` (eager, bf16, compile, fused seeds,
   device replay; with compile times) and ``fused_seeds.py --device <d> --precision bf16``
   (seeds=4 against single runs end to end), in this one command.

Writes benchmarks/out/gpu_check_<device>.json (and the two scripts' own outputs).
"""
from __future__ import annotations

import argparse
import contextlib
import json
import subprocess
import sys
import tempfile
import traceback
from pathlib import Path

import torch
from hydra import compose, initialize_config_dir

from discor_platform.__main__ import config_dir
from discor_platform.config.schema import register
from discor_platform.config.validate import validate
from discor_platform.logging.metadata import RunInfo

HERE = Path(__file__).resolve().parent
CASES = [("sac", "pendulum"), ("per_sac", "pendulum"), ("discor_sac", "pendulum"), ("dqn", "cartpole"),
         ("per_dqn", "cartpole"), ("discor_dqn", "cartpole"), ("per_dqn", "pong"), ("discor_dqn", "pong")]


def _sync_errors(device: str):
    if device.startswith("cuda"):
        return torch.cuda.set_sync_debug_mode  # "error": raise on a host sync, 0: off
    return None


def no_sync_updates(algo: str, env: str, device: str, updates: int = 4) -> str:
    """Warm up a smoke run on ``device`` with the replay there, then make ``updates``
    learning steps with synchronising CUDA calls raising. Returns "ok" or the error."""
    from discor_platform.lane import build_lane

    with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
        cfg = compose("config", overrides=["experiment=smoke", f"algo={algo}", f"env={env}", f"device={device}",
                                           "replay_device=device", "trainer.updates_per_step=1",
                                           "trainer.progress_bar=false"])
    validate(cfg)
    with tempfile.TemporaryDirectory() as tmp:
        lane = build_lane(cfg, Path(tmp), RunInfo(Path(tmp) / "run.json"), {}, 0)
        t = lane.trainer
        try:
            t.source.start()
            while t.step <= cfg.trainer.warmup_steps + updates:
                t.collect()
            t._learn(t.step - updates)  # compile caches, lazy optimiser state: before the check
            set_mode = _sync_errors(device)
            with contextlib.ExitStack() as stack:
                if set_mode is not None:
                    set_mode("error")
                    stack.callback(set_mode, 0)
                before = t.updates
                t._learn(t.step - updates)
            assert t.updates == before + updates, (t.updates, before)
            return "ok" if set_mode is not None else "ran (no sync check off CUDA)"
        except Exception:  # noqa: BLE001 - reported, the other cases still run
            return traceback.format_exc(limit=3)
        finally:
            lane.close()


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--device", default="cuda")
    p.add_argument("--quick", action="store_true", help="the sync checks only, no speed figures")
    a = p.parse_args()
    register()
    out = {"device": a.device, "torch": torch.__version__,
           "gpu": torch.cuda.get_device_name() if a.device.startswith("cuda") else None, "no_sync": {}}
    for algo, env in CASES:
        out["no_sync"][f"{algo}/{env}"] = result = no_sync_updates(algo, env, a.device)
        print(f"no host sync, {algo} on {env}: {result}", flush=True)
    if not a.quick:
        for script in (["update_speed.py", "--device", a.device],
                       ["fused_seeds.py", "--device", a.device, "--precision", "bf16"]):
            proc = subprocess.run([sys.executable, str(HERE / script[0]), *script[1:]], capture_output=True, text=True)
            out[script[0]] = proc.stdout.strip().splitlines()[-3:] if proc.returncode == 0 else proc.stderr[-2000:]
            print(script[0], *out[script[0]], sep="\n", flush=True)
    path = HERE / "out"
    path.mkdir(exist_ok=True)
    (path / f"gpu_check_{a.device.replace(':', '')}.json").write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
