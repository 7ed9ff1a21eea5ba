"""report --watch: a report that follows running runs, marked live, until they and their sweep
have ended; and the whole path through the CLI beside a real sweep."""
import json
import subprocess
import sys
import time

from conftest import TINY, make_run
from discor_platform.analysis import watch as watch_mod
from discor_platform.report import report


def _beat(run, status="running"):
    """run.json as a live run writes it: running, with a fresh heartbeat."""
    info = json.loads((run / "run.json").read_text())
    info.update(status=status, heartbeat=time.strftime("%Y-%m-%dT%H:%M:%S%z"))
    (run / "run.json").write_text(json.dumps(info))


def test_watch_rewrites_a_live_page_until_the_runs_and_the_sweep_end(tmp_path):
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    (sweep / "multirun.yaml").write_text("{}\n")
    run = make_run(tmp_path / "runs", seed=0)
    (sweep / "runs.txt").write_text(f"{run}\n")
    _beat(run)
    out, calls, naps = tmp_path / "out", [], []

    def write(live):
        calls.append(live)
        return report([sweep], out, quiet=True, live=live)

    def sleep(seconds):
        naps.append(seconds)
        if len(naps) == 1:
            page = (out / "index.html").read_text()
            assert 'id="live"' in page and 'http-equiv="refresh" content="7"' in page
            assert "1 of 1 runs are running" in page
            _beat(run, "finished")  # the run ends; the sweep has not said so yet
        elif len(naps) == 2:
            (sweep / watch_mod.ENDED).write_text("now\n")
        assert len(naps) < 5, "the watch did not stop"

    watch_mod.watch([sweep], write, every_s=7, sleep=sleep)
    assert calls == [7, 7, None] and naps == [7, 7]
    page = (out / "index.html").read_text()
    assert 'id="live"' not in page and "http-equiv" not in page  # the last report is an ordinary one


def test_watch_of_run_folders_stops_when_none_runs(tmp_path):
    run = make_run(tmp_path / "runs", seed=0)
    calls = []
    watch_mod.watch([tmp_path / "runs"], lambda live: calls.append(live), every_s=1, sleep=lambda s: None)
    assert calls == [None]  # nothing running: one ordinary report
    _beat(run)
    naps = []

    def sleep(seconds):
        naps.append(seconds)
        _beat(run, "failed")

    watch_mod.watch([tmp_path / "runs"], lambda live: calls.append(live), every_s=1, sleep=sleep)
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


def test_every_must_be_positive(tmp_path):
    make_run(tmp_path / "runs")
    proc = subprocess.run([sys.executable, "-m", "discor_platform.report", str(tmp_path / "runs"), "--watch",
                           "--every", "0"], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 2 and proc.stderr.strip().splitlines() == [
        "discor_platform.report: error: --every must be > 0 seconds, got 0"]
    assert not (tmp_path / "results").exists()
