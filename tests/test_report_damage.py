"""One damaged run never aborts a report: it is listed with the reason, the others reported."""
import subprocess
import sys

import pandas as pd

from discor_platform.analysis.collect import collect
from discor_platform.analysis.report import report
from conftest import make_run


def test_header_only_garbage_rows_and_missing_run_json_are_listed(tmp_path):
    for s in range(2):
        make_run(tmp_path, seed=s, values=(0.0, 1.0))
    header_only = make_run(tmp_path, seed=2)
    (header_only / "eval.csv").write_text("step,task,episodes,return_mean,return_std,success_rate\n")
    garbage = make_run(tmp_path, seed=3)
    with open(garbage / "eval.csv", "a") as f:
        f.write("garbage,line,@@@\n")
    orphan = make_run(tmp_path, seed=4)
    (orphan / "run.json").unlink()
    runs, skipped = collect([tmp_path])
    assert sorted(int(r.label["seed"]) for r in runs) == [0, 1]
    reasons = {s.path.name: s.reason for s in skipped}
    assert "no rows yet" in reasons["seed2"]
    assert "eval.csv line 4" in reasons["seed3"] and "'garbage'" in reasons["seed3"]
    assert "no run.json" in reasons["seed4"]
    page = report([tmp_path], tmp_path / "out", quiet=True).read_text()
    assert all(name in page for name in ("seed2", "seed3", "seed4"))
    assert pd.read_csv(tmp_path / "out" / "summary.csv")["n_seeds"].item() == 2


def test_summary_markdown_escapes_what_markdown_renders_as_html(tmp_path):
    make_run(tmp_path, env="<script>alert(1)</script>|x")
    report([tmp_path], tmp_path / "out", quiet=True)
    md = (tmp_path / "out" / "summary.md").read_text()
    assert "<script>" not in md and "&lt;script&gt;alert(1)&lt;/script&gt;\\|x" in md


def test_report_out_at_a_file_is_one_line(tmp_path):
    make_run(tmp_path / "runs")
    (tmp_path / "taken").write_text("x")
    proc = subprocess.run([sys.executable, "-m", "discor_platform.report", str(tmp_path / "runs"), "--out",
                           str(tmp_path / "taken")], capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.strip().count("\n") == 0 and "is a file" in proc.stderr


def test_a_killed_run_reads_stopped_within_minutes_by_its_heartbeat(tmp_path):
    import json
    import time


    alive, killed = make_run(tmp_path, seed=0, status="running"), make_run(tmp_path, seed=1, status="running")
    for run, age in ((alive, 0), (killed, 180)):
        info = json.loads((run / "run.json").read_text())
        info["heartbeat"] = time.strftime("%Y-%m-%dT%H:%M:%S%z", time.localtime(time.time() - age))
        (run / "run.json").write_text(json.dumps(info))
    status = {r.label["seed"]: r.status for r in collect([tmp_path])[0]}
    assert status == {"0": "running", "1": "stopped"}


def test_a_training_run_writes_its_heartbeat(workdir):
    import json

    from conftest import TINY, cli, run_dirs

    cli(TINY + ["trainer.total_steps=200"], workdir)
    (run_dir,) = run_dirs(workdir)
    assert "heartbeat" in json.loads((run_dir / "run.json").read_text())


def test_a_damaged_train_csv_keeps_the_runs_evaluations_and_says_so(tmp_path):
    good = make_run(tmp_path, seed=0, values=(0.0, 1.0))
    (good / "train.csv").write_text("step,critic_loss,discor_tau1\n10,1.5,10.0\n20,1.2,9.9\n")
    extra_field = make_run(tmp_path, seed=1, values=(0.0, 3.0))
    (extra_field / "train.csv").write_text("step,critic_loss\n10,1.5\n20,1.2,7,8\n")
    garbage = make_run(tmp_path, seed=2, values=(0.0, 5.0))
    (garbage / "train.csv").write_text("step,critic_loss\n10,1.5\n20,@@@\n")
    runs, skipped = collect([tmp_path])
    assert not skipped and sorted(int(r.label["seed"]) for r in runs) == [0, 1, 2]
    by_seed = {int(r.label["seed"]): r for r in runs}
    assert by_seed[0].notes == [] and by_seed[0].train["critic_loss"].tolist() == [1.5, 1.2]
    assert by_seed[1].train is None and "ParserError" in by_seed[1].notes[0]
    assert by_seed[2].train is None and "train.csv line 3: critic_loss='@@@' is not a number" in by_seed[2].notes[0]
    proc = subprocess.run([sys.executable, "-m", "discor_platform.report", str(tmp_path), "--out",
                           str(tmp_path / "out")], capture_output=True, text=True)
    assert proc.returncode == 0 and "Traceback" not in proc.stderr
    assert "3 runs (2 partly read), 0 skipped" in proc.stdout
    summary = pd.read_csv(tmp_path / "out" / "summary.csv")
    assert summary["n_seeds"].item() == 3 and summary["mean"].item() == 3.0  # last evaluations (1 + 3 + 5) / 3
    page = (tmp_path / "out" / "index.html").read_text()
    assert page.count("train.csv unreadable") == 2 and 'id="partly-read"' in page
