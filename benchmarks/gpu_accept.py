"""The GPU path's acceptance check: one command for the day a GPU is lent (sized for at most
9 minutes on one H100), everything it writes under --out (summary.md, accept.json):

    python benchmarks/gpu_accept.py --device cuda --out DIR [--wheels DIR] [--smoke]

On a machine with torch but not the platform's other packages, first (here, with network)
``bash benchmarks/gpu_wheels.sh .whl``, carry .whl, and pass ``--wheels .whl``: they are
installed offline into a folder of their own before anything else runs.

Sections, each "ok", "FAIL" with the failing operation's traceback, or "skip" with why:
  preflight     versions, the GPU, the packages the platform needs
  no_sync       learning steps of SAC, PER-SAC, DisCor-SAC, DQN, PER-DQN, DisCor-DQN (CartPole, and
                Pong with its frame replay on the device), MT10 DisCor-SAC, 4 fused seeds, bf16 and
                torch.compile, with the replay on the device, under
                torch.cuda.set_sync_debug_mode("error") (on CPU: every read of a tensor raises)
  cli           four smoke runs through the CLI with device=<d>
  determinism   the same run twice: bitwise-equal final checkpoints
  resume        SIGTERM after the first checkpoint, then the same command: the uninterrupted run's checkpoint
  cross_device  a checkpoint of <d> resumed on the other device kind (needs CUDA)
  memory        a 1M-frame Atari replay mirrored on the GPU (needs CUDA; expected 7.4-7.8 GB)
  speed         ms per learning step (update_speed.build: SAC, DisCor-SAC, 4 and 8 fused seeds, bf16,
                compile), kernels per SAC step (torch.profiler), env steps/s end to end (HalfCheetah one
                seed and seeds=8, MT10)
--smoke: every section at its smallest (tests/test_gpu_accept.py runs it on CPU).
Exit status 1 when a section fails.
"""
from __future__ import annotations

import argparse
import contextlib
import importlib.metadata
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
import traceback
from pathlib import Path

from gpu_accept_measures import Measures
from gpu_accept_tools import _count, _differences, _has, _summary, _wait_for, install_wheels

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
NEEDED = ("hydra-core", "omegaconf", "gymnasium", "numpy", "pandas", "tqdm", "pyyaml")
OPTIONAL = ("mujoco", "metaworld", "ale-py")  # HalfCheetah, MT10, Pong: their sections skip without them
SMOKE = ["experiment=smoke", "trainer.progress_bar=false", "threads=1"]


class Accept(Measures):
    def __init__(self, device: str, smoke: bool, env: dict):
        self.device, self.smoke = device, smoke
        self.cuda = device.startswith("cuda")
        self.env = dict(os.environ, WANDB_MODE="offline", WANDB_SILENT="true", PYTHONUNBUFFERED="1", **env)
        self.env.setdefault("PYTHONPATH", str(REPO))

    # ---- helpers ----------------------------------------------------------------------
    def cli(self, args, cwd, check=True, timeout=600):
        proc = subprocess.run([sys.executable, "-m", "discor_platform", *args], cwd=cwd, env=self.env,
                              capture_output=True, text=True, timeout=timeout)
        if check and proc.returncode != 0:
            raise RuntimeError(f"exit {proc.returncode}: {' '.join(args)}\n{proc.stderr[-3000:]}")
        return proc

    @staticmethod
    def final_state(cwd):
        from discor_platform.checkpoint import Checkpointer

        (run,) = [p.parent for p in Path(cwd, "results", "runs").rglob("run.json")]
        return Checkpointer(run / "checkpoints", 1).load_latest()

    @contextlib.contextmanager
    def no_host_sync(self):
        """CUDA raises on any operation that makes the host wait for the GPU; on the CPU every
        way a tensor's value reaches the host raises instead."""
        import torch

        if self.cuda:
            torch.cuda.set_sync_debug_mode("error")
            try:
                yield
            finally:
                torch.cuda.set_sync_debug_mode(0)
            return
        saved = {name: getattr(torch.Tensor, name) for name in
                 ("item", "cpu", "numpy", "tolist", "__float__", "__int__", "__bool__", "__index__")}

        def host_read(*a, **k):
            raise AssertionError("a learning step read a tensor back to the host")

        for name in saved:
            setattr(torch.Tensor, name, host_read)
        try:
            yield
        finally:
            for name, f in saved.items():
                setattr(torch.Tensor, name, f)

    # ---- sections ---------------------------------------------------------------------
    def preflight(self) -> dict:
        import torch

        found = {}
        for name in NEEDED + OPTIONAL:
            try:
                found[name] = importlib.metadata.version(name)
            except importlib.metadata.PackageNotFoundError:
                found[name] = None
        missing = [n for n in NEEDED if found[n] is None]
        if missing:
            raise RuntimeError(f"missing packages: {', '.join(missing)} (carry them: benchmarks/gpu_wheels.sh)")
        out = {"python": sys.version.split()[0], "torch": torch.__version__, "cuda": torch.version.cuda,
               "packages": found}
        if self.cuda:
            props = torch.cuda.get_device_properties(0)
            out.update(gpu=props.name, gpu_memory_gib=round(props.total_memory / 2 ** 30, 1),
                       capability=f"{props.major}.{props.minor}")
        return out

    def no_sync(self) -> dict:
        from discor_platform.inprocess import build_loop, compose_run

        cases = {f"{a}/{e}": [f"algo={a}", f"env={e}"] for a, e in
                 [("sac", "pendulum"), ("per_sac", "pendulum"), ("discor_sac", "pendulum"), ("dqn", "cartpole"),
                  ("per_dqn", "cartpole"), ("discor_dqn", "cartpole"), ("per_dqn", "pong"), ("discor_dqn", "pong"),
                  ("discor_sac", "mt10")]}
        cases.update({"discor_sac/pendulum seeds=4": ["algo=discor_sac", "env=pendulum", "seeds=4"],
                      "sac/pendulum bf16": ["algo=sac", "env=pendulum", "precision=bf16"],
                      "discor_sac/pendulum compile": ["algo=discor_sac", "env=pendulum", "compile=true"]})
        if self.smoke:
            cases = {k: v for k, v in cases.items() if k in ("sac/pendulum", "per_dqn/cartpole",
                                                             "discor_sac/pendulum seeds=4")}
        results, failed = {}, []
        for name, overrides in cases.items():
            if ("pong" in name and not _has("ale_py")) or ("mt10" in name and not _has("metaworld")):
                results[name] = "skip: its suite is not installed"
                continue
            seeds = int(next((o.split("=")[1] for o in overrides if o.startswith("seeds=")), 0))
            cfg = compose_run(SMOKE + [f"device={self.device}", "replay_device=device", "trainer.updates_per_step=1",
                                       *[o for o in overrides if not o.startswith("seeds=")]])
            with tempfile.TemporaryDirectory() as root:
                loop, lanes = build_loop(cfg, Path(root), seeds)
                try:
                    for t in getattr(loop, "lanes", [loop]):
                        t.source.start()
                    first = getattr(loop, "lanes", [loop])[0]
                    while first.updates < 8:  # compile, lazy optimiser state (and 4 steps past the warm-up)
                        loop.advance()
                    before = first.updates
                    with self.no_host_sync():
                        loop._learn(loop.step - 4)
                    assert first.updates == before + 4, (first.updates, before)
                    results[name] = "ok"
                except Exception:  # noqa: BLE001 - reported, the other cases still run
                    results[name] = traceback.format_exc(limit=4)
                    failed.append(name)
                finally:
                    for lane in lanes:
                        lane.close()
        if failed:
            raise RuntimeError("host syncs in learning steps: " + "; ".join(f"{k}: {results[k]}" for k in failed))
        return results

    def cli_runs(self) -> dict:
        runs = [["env=pendulum", "algo=sac"], ["env=pendulum", "algo=per_sac"], ["env=pendulum", "algo=discor_sac"],
                ["env=cartpole", "algo=discor_dqn"]]
        out = {}
        for args in runs[:2] if self.smoke else runs:
            with tempfile.TemporaryDirectory() as cwd:
                t0 = time.perf_counter()
                proc = self.cli(SMOKE + [f"device={self.device}", *args], cwd)
                assert "finished" in proc.stdout, proc.stdout[-2000:]
                out[" ".join(args)] = f"{time.perf_counter() - t0:.1f} s"
        return out

    def _run_args(self, device=None):
        return SMOKE + [f"device={device or self.device}", "env=pendulum", "algo=discor_sac",
                        "trainer.total_steps=600", "trainer.checkpoint_every=200"]

    def determinism(self) -> dict:
        import torch

        with tempfile.TemporaryDirectory() as a, tempfile.TemporaryDirectory() as b:
            self.cli(self._run_args(), a)
            self.cli(self._run_args(), b)
            (sa, x), (sb, y) = self.final_state(a), self.final_state(b)
            differ = _differences(x["agent"], y["agent"], torch)
            assert sa == sb and not differ, f"checkpoints differ at {differ[:5]}"
        return {"final step": sa, "agent tensors compared": _count(x["agent"], torch)}

    def resume(self) -> dict:
        import torch

        with tempfile.TemporaryDirectory() as ref, tempfile.TemporaryDirectory() as cut:
            self.cli(self._run_args(), ref)
            proc = subprocess.Popen([sys.executable, "-m", "discor_platform", *self._run_args()], cwd=cut,
                                    env=self.env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            _wait_for(lambda: list(Path(cut).rglob("checkpoints/step_*/COMPLETE")) or proc.poll() is not None)
            stopped_early = proc.poll() is None
            proc.send_signal(signal.SIGTERM)
            proc.communicate(timeout=300)
            again = self.cli(self._run_args(), cut)
            (sa, x), (sb, y) = self.final_state(ref), self.final_state(cut)
            differ = _differences(x["agent"], y["agent"], torch)
            assert sa == sb and not differ, f"the resumed run differs at {differ[:5]}"
        return {"stopped before the end": stopped_early, "resumed": "resuming" in again.stdout}

    def cross_device(self) -> dict:
        if not self.cuda:
            return {"skip": "needs CUDA (the CPU side is tests/test_resume_devices.py)"}
        out = {}
        for first, then in (("cuda", "cpu"), ("cpu", "cuda")):
            with tempfile.TemporaryDirectory() as cwd:
                same_dir = ["hydra.run.dir=run"]  # the device names the run directory: resume this one
                proc = subprocess.Popen([sys.executable, "-m", "discor_platform", *self._run_args(first), *same_dir],
                                        cwd=cwd, env=self.env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                        text=True)
                _wait_for(lambda: list(Path(cwd).rglob("checkpoints/step_*/COMPLETE")) or proc.poll() is not None)
                proc.send_signal(signal.SIGTERM)
                proc.communicate(timeout=300)
                resumed = self.cli([*self._run_args(then), *same_dir], cwd)
                assert "finished" in resumed.stdout, resumed.stdout[-2000:]
                out[f"{first} -> {then}"] = "finished" + (" (resumed)" if "resuming" in resumed.stdout else "")
        return out

    SECTIONS = ("preflight", "no_sync", "cli_runs", "determinism", "resume", "cross_device", "memory", "speed")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--device", default="cuda")
    p.add_argument("--out", required=True, type=Path)
    p.add_argument("--wheels", type=Path, help="a folder of wheels to install offline first (gpu_wheels.sh)")
    p.add_argument("--smoke", action="store_true", help="every section at its smallest")
    p.add_argument("--only", nargs="*", choices=Accept.SECTIONS, help="these sections alone")
    a = p.parse_args()
    env = install_wheels(a.wheels) if a.wheels else {}
    sys.path.insert(0, str(REPO))
    accept = Accept(a.device, a.smoke, env)
    a.out.mkdir(parents=True, exist_ok=True)
    report, t_start = {"device": a.device, "smoke": a.smoke, "sections": {}}, time.perf_counter()
    for name in a.only or Accept.SECTIONS:
        t0 = time.perf_counter()
        try:
            detail = getattr(accept, name)()
            status = "skip" if isinstance(detail, dict) and "skip" in detail else "ok"
        except Exception:  # noqa: BLE001 - the failing operation's traceback, then the next section
            detail, status = traceback.format_exc(), "FAIL"
        report["sections"][name] = {"status": status, "seconds": round(time.perf_counter() - t0, 1), "detail": detail}
        print(f"[{status}] {name} ({report['sections'][name]['seconds']} s)", flush=True)
        if status == "FAIL":
            print(detail, file=sys.stderr, flush=True)
        (a.out / "accept.json").write_text(json.dumps(report, indent=2, default=str))  # kept if a later one hangs
    report["seconds"] = round(time.perf_counter() - t_start, 1)
    (a.out / "accept.json").write_text(json.dumps(report, indent=2, default=str))
    (a.out / "summary.md").write_text(_summary(report))
    return 1 if any(s["status"] == "FAIL" for s in report["sections"].values()) else 0


if __name__ == "__main__":
    sys.exit(main())
