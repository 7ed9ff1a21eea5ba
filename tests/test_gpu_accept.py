"""benchmarks/gpu_accept.py, the GPU acceptance script, in its CPU smoke form: it must run
here before the day it runs on a GPU. The default run takes its quick sections (the CLI,
determinism and resume sections repeat what test_resume.py checks); -m slow runs them all."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "gpu_accept.py"


def _accept(tmp_path, *only):
    out = tmp_path / "accept"
    proc = subprocess.run([sys.executable, str(SCRIPT), "--device", "cpu", "--smoke", "--out", str(out),
                           *(["--only", *only] if only else [])], capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    report = json.loads((out / "accept.json").read_text())
    summary = (out / "summary.md").read_text()
    return report, summary


def test_the_acceptance_scripts_quick_sections_pass_on_cpu(tmp_path):
    report, summary = _accept(tmp_path, "preflight", "no_sync", "memory", "speed")
    sections = report["sections"]
    assert [s["status"] for s in sections.values()] == ["ok", "ok", "skip", "ok"]
    assert set(sections["no_sync"]["detail"].values()) == {"ok"} and len(sections["no_sync"]["detail"]) == 3
    assert sections["speed"]["detail"]["ms per learning step: sac fp32 seeds=1"] > 0
    assert "| no_sync | ok |" in summary


@pytest.mark.slow
def test_every_section_of_the_acceptance_script_passes_on_cpu(tmp_path):
    report, _ = _accept(tmp_path)
    assert {name: s["status"] for name, s in report["sections"].items()} == {
        "preflight": "ok", "no_sync": "ok", "cli_runs": "ok", "determinism": "ok", "resume": "ok",
        "cross_device": "skip", "memory": "skip", "speed": "ok"}
