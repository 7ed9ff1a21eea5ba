"""ruff over the whole repository, with the configuration in pyproject.toml (line length,
pyflakes, pycodestyle, a complexity limit), and no Python file over 300 lines: CI runs both as part of
the test suite."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_finds_nothing():
    proc = subprocess.run([sys.executable, "-m", "ruff", "check", "--output-format", "concise", "."], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert "No module named ruff" not in proc.stderr, "ruff is in the test extra: pip install -e \".[test]\""
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]


def test_no_python_file_over_300_lines():
    # small files with one job: a file past 300 lines is split by subject, not trimmed
    tracked = subprocess.run(["git", "ls-files", "*.py"], cwd=ROOT, capture_output=True, text=True, check=True)
    sizes = {name: len((ROOT / name).read_text().splitlines()) for name in tracked.stdout.split()}
    assert sizes, "git ls-files found no Python file"
    assert {name: n for name, n in sizes.items() if n > 300} == {}
