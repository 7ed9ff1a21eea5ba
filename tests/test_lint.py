"""ruff over the whole repository, with the configuration in pyproject.toml (line length,
pyflakes, pycodestyle, a complexity limit): CI runs it as part of the test suite."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_finds_nothing():
    proc = subprocess.run([sys.executable, "-m", "ruff", "check", "--output-format", "concise", "."], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert "No module named ruff" not in proc.stderr, "ruff is in the test extra: pip install -e \".[test]\""
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]
