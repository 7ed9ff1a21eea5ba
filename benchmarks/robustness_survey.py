"""The hostile-user survey behind the README's reliability claims, re-measured in one command:

  bad inputs   each command below must exit non-zero with one error line and no traceback,
               before any compute, leaving its working directory empty
  kill/resume  a run SIGKILLed (or SIGTERMed) at a random point after its first checkpoint,
               then re-run, must end with the eval.csv and train.csv of an uninterrupted run
  disk full    a run on a 3 MB tmpfs fails in one line, leaves no temporary file and a valid
               run.json, and resumes identical once space is freed (needs root for mount)
  damaged runs the report lists every damaged run directory with its reason and still writes
  damaged      a killed run's directory damaged one way per case: its re-run refuses in one line
               and changes nothing
  long         a diverging run, an evaluation episode that never ends, a 10^6-row report

python benchmarks/robustness_survey.py [--kills 10] [--terms 3]   (~10 min on 2 cores)
"""
from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from robustness_common import RESUME_ARGS, ROOT, TINY, _cli, _run_dir, _train_rows
from robustness_inputs import bad_inputs


def _interrupted_matches(reference: Path, sig: int, delay: float, cwd: Path) -> bool:
    env = dict(os.environ, WANDB_MODE="offline")
    proc = subprocess.Popen([sys.executable, "-m", "discor_platform", *RESUME_ARGS], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.time()
    while not list(cwd.rglob("checkpoints/step_*/COMPLETE")):
        if proc.poll() is not None or time.time() - t0 > 300:
            raise RuntimeError("the run ended before its first checkpoint")
        time.sleep(0.05)
    time.sleep(delay)
    if proc.poll() is not None:
        raise RuntimeError("the run ended before the signal: make it longer")
    proc.send_signal(sig)
    proc.communicate(timeout=300)
    out = _cli(RESUME_ARGS, cwd)
    run = _run_dir(cwd)
    return (out.returncode == 0 and (run / "eval.csv").read_text() == (reference / "eval.csv").read_text()
            and _train_rows(run) == _train_rows(reference))


def kill_resume(kills: int, terms: int, rng: random.Random):
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "ref").mkdir()
        _cli(RESUME_ARGS, tmp / "ref").check_returncode()
        reference = _run_dir(tmp / "ref")
        results = {"SIGKILL": [], "SIGTERM": []}
        for i, (name, sig) in enumerate([("SIGKILL", signal.SIGKILL)] * kills + [("SIGTERM", signal.SIGTERM)] * terms):
            cwd = tmp / f"run{i}"
            cwd.mkdir()
            results[name].append(_interrupted_matches(reference, sig, rng.uniform(0.0, 2.0), cwd))
        return results


def disk_full():
    with tempfile.TemporaryDirectory() as tmp:
        disk = Path(tmp) / "disk"
        disk.mkdir()
        if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=3m", "tmpfs", str(disk)],
                          capture_output=True).returncode:
            return "not measured (mounting a tmpfs needs root)"
        try:
            # 256x256 networks: a checkpoint (networks, Adam, replay) no longer fits in 3 MB
            base = TINY + ["trainer.total_steps=600", "trainer.eval_every=200", "trainer.checkpoint_every=100",
                           "trainer.warmup_steps=100", "trainer.eval_episodes=1", "algo.hidden_sizes=[256,256]",
                           "seed=5"]
            args = base + [f"hydra.run.dir={disk}/run"]
            ref = Path(tmp) / "ref"
            ref.mkdir()
            _cli(base + [f"hydra.run.dir={ref}/run"], ref).check_returncode()
            full = _cli(args, tmp)
            err = [ln for ln in full.stderr.splitlines() if ln.startswith("discor_platform: error")]
            info = json.loads((disk / "run" / "run.json").read_text())
            temporaries = [str(p.relative_to(disk)) for p in disk.rglob("*") if ".tmp" in p.name]
            subprocess.run(["mount", "-o", "remount,size=256m", str(disk)], check=True)
            again = _cli(args, tmp)
            same = (again.returncode == 0 and (disk / "run" / "eval.csv").read_text()
                    == (ref / "run" / "eval.csv").read_text())
            return (f"exit {full.returncode}, {len(err)} error line ({err[-1] if err else ''!r}), "
                    f"no traceback: {'Traceback' not in full.stderr}, run.json {info.get('status')!r}, "
                    f"temporaries left {temporaries or 'none'}; after freeing space: resumed identical {same}")
        finally:
            subprocess.run(["umount", "-l", str(disk)], check=False)


def damaged_runs():
    """Six runs, five damaged in different ways; the report must list the five and keep one."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        args = ["-m"] + TINY + ["trainer.total_steps=200", "trainer.eval_every=100", "seed=0,1,2,3,4,5"]
        _cli(args, tmp).check_returncode()
        runs = sorted(p.parent for p in tmp.rglob("run.json") if "sweeps" not in str(p))
        header = (runs[1] / "eval.csv").read_text().splitlines()[0]
        (runs[1] / "eval.csv").write_text(header + "\n")                       # killed before its first row
        with open(runs[2] / "eval.csv", "a") as f:
            f.write("garbage,line,@@@\n")                                      # a garbage row
        (runs[3] / "run.json").unlink()                                        # no run.json
        (runs[4] / "run.json").write_text('{"status": "runn')                  # a torn run.json
        (runs[5] / ".hydra" / "config.yaml").unlink()                          # no saved config
        out = subprocess.run([sys.executable, "-m", "discor_platform.report", str(tmp / "results" / "runs"),
                              "--out", str(tmp / "report")], capture_output=True, text=True)
        page = tmp / "report" / "index.html"
        html = page.read_text() if page.is_file() else ""
        listed = sum(os.path.relpath(r, tmp / "report") in html for r in runs[1:])  # the dashboard's skipped list
        return (f"report exit {out.returncode}, traceback {'Traceback' in out.stderr}, damaged runs listed "
                f"with a reason {listed}/5; it says: "
                f"{out.stdout.strip().splitlines()[-1] if out.stdout.strip() else ''}")


def damaged_directories():
    """A run killed once, then damaged in one way per case: its re-run must refuse in one line
    (or, for a non-UTF-8 byte in a log, drop that line and resume), and lose nothing."""
    cases = {
        "checkpoints/ a file": lambda d: (_rmtree(d / "checkpoints"), (d / "checkpoints").write_text("x")),
        "run.json a folder": lambda d: ((d / "run.json").unlink(), (d / "run.json").mkdir()),
        "run.json torn": lambda d: (d / "run.json").write_text('{"status": "runn'),
        "run.json empty": lambda d: (d / "run.json").write_text(""),
        "config.yaml garbage": lambda d: (d / ".hydra" / "config.yaml").write_text(": : [\n"),
        "config.yaml a list": lambda d: (d / ".hydra" / "config.yaml").write_text("[1, 2]\n"),
        "eval.csv a folder": lambda d: ((d / "eval.csv").unlink(), (d / "eval.csv").mkdir()),
        "a misnamed checkpoint (step_abc)": lambda d: (d / "checkpoints" / "step_abc").mkdir(),
        "a checkpoint become a file": lambda d: _as_file(sorted((d / "checkpoints").glob("step_*"))[-1]),
        "a changed log layout (trainer.mc_value_error=false)": None,
    }
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for i, (what, damage) in enumerate(cases.items()):
            cwd = Path(tmp) / f"case{i}"
            cwd.mkdir()
            proc = subprocess.Popen([sys.executable, "-m", "discor_platform", *RESUME_ARGS], cwd=cwd,
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            while not list(cwd.rglob("checkpoints/step_*/COMPLETE")):
                time.sleep(0.05)
            proc.kill()
            proc.communicate()
            run = _run_dir(cwd) if list(cwd.rglob("run.json")) else next(cwd.rglob("checkpoints")).parent
            extra = []
            if damage is None:
                extra = ["trainer.mc_value_error=false"]
            else:
                damage(run)
            before = _snapshot(run)
            out = _cli(RESUME_ARGS + extra, cwd)
            lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
            problems = [p for p, bad in (("accepted", out.returncode == 0), ("traceback", "Traceback" in out.stderr),
                                         (f"{len(lines)} stderr lines", len(lines) != 1),
                                         ("changed the directory", _snapshot(run) != before)) if bad]
            rows.append((what, problems, lines[-1] if lines else ""))
    return rows


def _as_file(path: Path):
    _rmtree(path)
    path.write_text("x")


def _rmtree(path: Path):
    import shutil

    shutil.rmtree(path)


def _snapshot(run: Path):
    return {str(p.relative_to(run)): (p.read_bytes() if p.is_file() else "dir") for p in sorted(run.rglob("*"))}


def diverged_and_long():
    """A run that diverges, an evaluation episode that never ends, a report over 10^6 rows."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "div").mkdir()
        out = _cli(TINY + ["env=pendulum", "algo.critic_lr=1e30"], tmp / "div")
        info = json.loads(_run_dir(tmp / "div").joinpath("run.json").read_text())
        said = [ln for ln in out.stderr.splitlines() if "diverged" in ln]
        diverged = f"exit {out.returncode}, run.json {info.get('status')!r} at {info.get('diverged')}, said: {said[:1]}"
        (tmp / "long").mkdir()
        try:
            long = _cli(TINY + ["env=pendulum", "env.max_episode_steps=1000000000000", "trainer.total_steps=200",
                                "trainer.eval_every=100", "trainer.warmup_steps=100"], tmp / "long", timeout=90)
            err = long.stderr
        except subprocess.TimeoutExpired as stop:
            err = (stop.stderr or b"").decode() if isinstance(stop.stderr, bytes) else (stop.stderr or "")
        progress = [ln for ln in err.splitlines() if "has run" in ln]
        long = f"{len(progress)} progress lines in 90 s, the first: {progress[:1]}"
        runs = tmp / "big" / "runs" / "pendulum" / "sac" / "seed0"
        (runs / ".hydra").mkdir(parents=True)
        (runs / ".hydra" / "config.yaml").write_text("seed: 0\nalgo: {name: sac, weighting: {name: uniform}}\n"
                                                     "env: {name: pendulum, suite: classic}\n")
        (runs / "run.json").write_text(json.dumps({"status": "finished"}))
        import numpy as np
        import pandas as pd

        n = 1_000_000
        pd.DataFrame({"step": np.arange(n) * 10, "task": "pendulum", "episodes": 5,
                      "return_mean": np.random.default_rng(0).normal(size=n), "return_std": 0.0,
                      "success_rate": ""}).to_csv(runs / "eval.csv", index=False)
        t0 = time.time()
        rep = subprocess.run([sys.executable, "-m", "discor_platform.report", str(tmp / "big" / "runs"), "--out",
                              str(tmp / "big" / "report")], capture_output=True, text=True)
        stages = [ln for ln in rep.stderr.splitlines() if ln.endswith("...")]
        big = f"exit {rep.returncode} in {time.time() - t0:.0f} s, {len(stages)} progress lines"
        return diverged, long, big


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--kills", type=int, default=10)
    parser.add_argument("--terms", type=int, default=3)
    parser.add_argument("--only", choices=["inputs", "resume", "disk", "report", "damaged", "long"])
    parser.add_argument("--seed", type=int, default=0)
    a = parser.parse_args()
    os.chdir(ROOT)
    if a.only in (None, "inputs"):
        rows = bad_inputs()
        kinds = sorted({r[0] for r in rows})
        print("| kind | refused cleanly / tried |\n|---|---|")
        for k in kinds:
            mine = [r for r in rows if r[0] == k]
            print(f"| {k} | {sum(not r[2] for r in mine)} / {len(mine)} |")
        print(f"| all | {sum(not r[2] for r in rows)} / {len(rows)} |")
        for kind, args, problems, last, _ in rows:
            if problems:
                print(f"  NOT CLEAN ({kind}) {args}: {', '.join(problems)}; last line: {last[:200]}")
        print(f"slowest refusal {max(r[4] for r in rows):.1f} s, median "
              f"{sorted(r[4] for r in rows)[len(rows) // 2]:.1f} s")
    if a.only in (None, "resume"):
        res = kill_resume(a.kills, a.terms, random.Random(a.seed))
        for name, ok in res.items():
            print(f"{name} at a random point, re-run: {sum(ok)} / {len(ok)} identical")
    if a.only in (None, "disk"):
        print("disk full:", disk_full())
    if a.only in (None, "report"):
        print("damaged runs:", damaged_runs())
    if a.only in (None, "damaged"):
        rows = damaged_directories()
        print(f"damaged run directories refused in one line, nothing changed: "
              f"{sum(not r[1] for r in rows)} / {len(rows)}")
        for what, problems, last in rows:
            print(f"  {'ok' if not problems else 'NOT CLEAN: ' + ', '.join(problems)} ({what}): {last[:160]}")
    if a.only in (None, "long"):
        diverged, long, big = diverged_and_long()
        print("diverging run:", diverged)
        print("endless evaluation episode:", long)
        print("report over a 10^6-row eval.csv:", big)


if __name__ == "__main__":
    main()
