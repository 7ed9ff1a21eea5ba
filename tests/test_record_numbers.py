"""The record's numbers regenerate from its runs' committed files by today's code: tables.md and
verdicts.md, as results/regenerate.sh writes them, are the bytes committed (a change to the
collection, the config history or a verdict's rule that moves a number fails here)."""
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("script,written", [("tables.py", "tables.md"), ("verdicts.py", "verdicts.md")])
def test_the_records_tables_and_verdicts_regenerate_byte_for_byte(script, written):
    proc = subprocess.run([sys.executable, str(ROOT / "results" / script)], cwd=ROOT, capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout == (ROOT / "results" / written).read_text(), f"results/{written} differs from {script}'s output"
