import os
import subprocess
import sys
from pathlib import Path

import pytest

# Small, fast settings for end-to-end runs of the real CLI.
TINY = ["experiment=smoke", "trainer.progress_bar=false", "threads=1"]


def cli(args, cwd, timeout=300, env=None, check=True):
    """Run `python -m discor_platform` as a user would, in its own working directory."""
    full_env = dict(os.environ, WANDB_MODE="offline", WANDB_SILENT="true", **(env or {}))
    proc = subprocess.run([sys.executable, "-m", "discor_platform", *args], cwd=cwd, env=full_env,
                          capture_output=True, text=True, timeout=timeout)
    if check and proc.returncode != 0:
        raise AssertionError(f"exit {proc.returncode}\nstdout:\n{proc.stdout}\nstderr:\n{proc.stderr}")
    return proc


def run_dirs(cwd: Path):
    return sorted(p.parent for p in Path(cwd, "results", "runs").rglob("run.json"))


@pytest.fixture
def workdir(tmp_path):
    return tmp_path
