"""report --watch: a report that follows running runs, marked live, until they and their sweep
have ended; and the whole path through the CLI beside a real sweep."""
import json
import os
import socket
import subprocess
import sys
import time

import pytest

from conftest import TINY, make_run
from discor_platform.analysis import watch as watch_mod
from discor_platform.analysis.report import report


def _beat(run, status="running"):
    """run.json as a live run writes it: running, with a fresh heartbeat."""
    info = json.loads((run / "run.json").read_text())
    info.update(status=status, heartbeat=time.strftime("%Y-%m-%dT%H:%M:%S%z"))
    (run / "run.json").write_text(json.dumps(info))


def _sweep(tmp_path, pid=None):
    """A sweep folder whose one run is live; its launcher is this process unless ``pid``."""
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    (sweep / "multirun.yaml").write_text("{}\n")
    (sweep / watch_mod.LAUNCHER).write_text(json.dumps({"pid": pid or os.getpid(), "host": socket.gethostname()}))
    run = make_run(tmp_path / "runs", seed=0)
    (sweep / "runs.txt").write_text(f"{run}\n")
    _beat(run)
    return sweep, run


def _render(paths, calls):
    def render(folder, live):
        calls.append(live)
        return report(paths, folder, quiet=True, live=live)
    return render


def test_watch_rewrites_a_live_page_until_the_runs_and_the_sweep_end(tmp_path):
    sweep, run = _sweep(tmp_path)
    out, calls, naps = tmp_path / "out", [], []

    def sleep(seconds):
        naps.append(seconds)
        if len(naps) == 1:
            page = (out / "index.html").read_text()
            assert 'id="live"' in page and 'http-equiv="refresh" content="7"' in page
            assert "1 of the 1 runs shown are running" in page
            assert not (tmp_path / ".out.draft").exists()  # drawn beside the folder, swapped in whole
            _beat(run, "finished")  # the run ends; the sweep has not said so yet
        elif len(naps) == 2:
            (sweep / watch_mod.ENDED).write_text("now\n")
        assert len(naps) < 5, "the watch did not stop"

    assert watch_mod.watch([sweep], out, _render([sweep], calls), every_s=7, sleep=sleep) == out / "index.html"
    assert calls == [7, 7, None] and naps == [7, 7]
    page = (out / "index.html").read_text()
    assert 'id="live"' not in page and "http-equiv" not in page  # the last report is an ordinary one
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "runs", "sweep"]  # no draft left


def test_a_sweep_whose_launcher_died_without_ending_is_over(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    sweep, run = _sweep(tmp_path, pid=int(dead.stdout))
    _beat(run, "failed")  # a job failed: Hydra raises and never reaches on_multirun_end
    calls = []
    watch_mod.watch([sweep], tmp_path / "out", _render([sweep], calls), every_s=1, sleep=lambda s: None)
    assert calls == [None]


def test_a_run_with_no_evaluation_yet_keeps_the_watch_going(tmp_path):
    run = make_run(tmp_path / "runs", seed=0)
    calls = []
    watch_mod.watch([tmp_path / "runs"], tmp_path / "out", _render([tmp_path / "runs"], calls), every_s=1,
                    sleep=lambda s: None)
    assert calls == [None]  # nothing running: one ordinary report
    (run / "eval.csv").unlink()  # starting: no evaluation yet, so the report skips it
    _beat(run)
    naps = []

    def sleep(seconds):
        naps.append(seconds)
        _beat(run, "failed")

    watch_mod.watch([tmp_path / "runs"], tmp_path / "out", _render([tmp_path / "runs"], calls), every_s=1,
                    sleep=sleep)
    assert calls == [None, 1, None] and naps == [1]


def test_report_watch_follows_a_real_sweep_and_exits_when_it_ends(tmp_path):
    sweep = tmp_path / "sweep"
    args = ["-m", *TINY, "env=pendulum", "algo=sac", "seed=0,1", "trainer.total_steps=2000", "trainer.eval_every=250",
            "trainer.mc_value_error=false", f"hydra.sweep.dir={sweep}"]
    job = subprocess.Popen([sys.executable, "-m", "discor_platform", *args], cwd=tmp_path,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    deadline = time.time() + 120
    while not (sweep / "multirun.yaml").is_file() and time.time() < deadline:
        time.sleep(0.2)
    out = tmp_path / "live"
    watcher = subprocess.Popen([sys.executable, "-m", "discor_platform.report", str(sweep), "--out", str(out),
                                "--watch", "--every", "1"], cwd=tmp_path, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    seen_live = False
    while job.poll() is None and time.time() < deadline:
        page = out / "index.html"
        seen_live |= page.is_file() and 'id="live"' in page.read_text()
        time.sleep(0.3)
    assert job.wait(timeout=60) == 0, job.stdout.read()
    _, err = watcher.communicate(timeout=120)
    assert watcher.returncode == 0, err
    assert seen_live, err  # a page was written while the sweep ran
    assert (sweep / "ended").is_file()
    final = (out / "index.html").read_text()
    assert 'id="live"' not in final and final.count('<tr class="run"') == 2


@pytest.mark.parametrize("every", ["0", "-3", "nan", "inf"])
def test_every_must_be_a_positive_number_of_seconds(tmp_path, every):
    make_run(tmp_path / "runs")
    proc = subprocess.run([sys.executable, "-m", "discor_platform.report", str(tmp_path / "runs"), "--watch",
                           "--every", every], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert "--every must be a number of seconds > 0" in proc.stderr
    assert not (tmp_path / "results").exists()


def test_the_watch_may_not_write_the_sweeps_own_report_folder(tmp_path):
    sweep, _ = _sweep(tmp_path)
    proc = subprocess.run([sys.executable, "-m", "discor_platform.report", str(sweep), "--watch",
                           "--out", str(sweep / "report")], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 2 and proc.stderr.strip().splitlines() == [
        f"discor_platform.report: error: --out {sweep / 'report'} is where the sweep writes its own report when it "
        "ends; watch into another folder (e.g. --out live)"]
    assert not (sweep / "report").exists()
