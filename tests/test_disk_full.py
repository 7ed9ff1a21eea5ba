"""A full disk: one line naming the file, run.json left valid, every temporary file removed
(and swept on the next start), and after space is freed the re-run resumes identical."""
import json
import os
import subprocess
import sys

import pytest

from conftest import TINY, cli, run_dirs

ARGS = TINY + ["trainer.total_steps=600", "trainer.eval_every=200", "trainer.checkpoint_every=100",
               "trainer.warmup_steps=100", "trainer.eval_episodes=1", "algo.hidden_sizes=[256,256]", "seed=5"]


def _mount(path, size):
    return subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)], capture_output=True)


def test_a_full_disk_fails_in_one_line_and_resumes_identical_after_space_is_freed(tmp_path):
    disk = tmp_path / "disk"
    disk.mkdir()
    if _mount(disk, "3m").returncode:
        pytest.skip("cannot mount a small tmpfs here (needs root)")
    try:
        run_dir = disk / "run"
        args = ARGS + [f"hydra.run.dir={run_dir}"]
        proc = subprocess.run([sys.executable, "-m", "discor_platform", *args], cwd=tmp_path, capture_output=True,
                              text=True, env=dict(os.environ, WANDB_MODE="offline"), timeout=300)
        assert proc.returncode == 1, proc.stderr
        # one error line; the run's evaluation lines (its progress bar is off) are no error
        lines = [ln for ln in proc.stderr.splitlines() if ln.strip() and "evaluation return" not in ln]
        assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
        assert "no space left on device writing" in lines[0] and str(run_dir) in lines[0]
        info = json.loads((run_dir / "run.json").read_text())  # valid JSON, whatever it could record
        assert info["status"] in ("failed", "running")
        leftovers = [p for p in run_dir.rglob("*") if p.name.endswith(".tmp") or p.name.startswith(".tmp_step_")]
        assert leftovers == []
        subprocess.run(["mount", "-o", "remount,size=256m", str(disk)], check=True)  # space freed
        cli(args, tmp_path)
        reference = tmp_path / "reference"
        cli(ARGS, reference.mkdir() or reference)
        (ref_dir,) = run_dirs(reference)
        assert (run_dir / "eval.csv").read_text() == (ref_dir / "eval.csv").read_text()
        assert json.loads((run_dir / "run.json").read_text())["status"] == "finished"
        assert not list(run_dir.rglob(".tmp_step_*"))
    finally:
        subprocess.run(["umount", "-l", str(disk)], check=False)
