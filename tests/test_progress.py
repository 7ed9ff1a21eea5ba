"""What a run with its bar off and a sweep say while they work (a preset's runs take hours)."""
import re

from conftest import TINY, cli
from discor_platform import progress


def test_durations_read_as_a_person_writes_them():
    assert [progress.duration(s) for s in (7, 67, 400, 3600 * 2 + 60 * 5 + 20)] == \
        ["7 s", "1 min 07 s", "6 min 40 s", "2 h 05 min"]


def test_a_sweep_job_says_which_it_is_and_how_long_the_sweep_has_left(monkeypatch, capsys):
    environ = {}
    monkeypatch.setattr(progress.time, "time", lambda: 1000.0)
    progress.announce_sweep(10, environ)
    progress.say_sweep_job(0, environ)
    monkeypatch.setattr(progress.time, "time", lambda: 1100.0)
    progress.say_sweep_job(2, environ)  # two jobs took 100 s: 8 to go at 50 s each
    assert capsys.readouterr().err.splitlines() == [
        "discor_platform: sweep job 1 of 10, 0 s since the sweep began",
        "discor_platform: sweep job 3 of 10, 1 min 40 s since the sweep began; about 6 min 40 s left"]
    progress.say_sweep_job(0, {})  # not a sweep the pre-check counted: nothing
    assert capsys.readouterr().err == ""


def test_evaluation_lines_say_step_return_speed_and_time_left(monkeypatch, capsys, tmp_path):
    clock = iter([0.0, 10.0, 12.0, 50.0])
    monkeypatch.setattr(progress.time, "monotonic", lambda: next(clock))
    say = progress.EvaluationLines(tmp_path / "seed0", total_steps=5000, every_s=30.0)
    say(0, -1500.0)      # the first: said
    say(1000, -900.0)    # 10 s later: 100 steps/s, but within 30 s of the last line: not said
    say(1200, -800.0)    # still within 30 s
    say(4000, -200.0)    # 50 s: 4000 steps in 50 s = 80 steps/s, 1000 left = 12.5 s
    lines = capsys.readouterr().err.splitlines()
    assert [re.sub(r"^discor_platform: \S+: ", "", line) for line in lines] == [
        "step 0 of 5,000, evaluation return -1500",
        "step 4,000 of 5,000, evaluation return -200, 80 steps/s, about 12 s to go"]


def test_a_sweep_with_the_bar_off_says_its_jobs_and_their_evaluations(workdir):
    out = cli(["-m", *TINY, "env=pendulum", "seed=0,1"], workdir)
    said = [line for line in out.stderr.splitlines() if line.startswith("discor_platform: ")]
    jobs = [line for line in said if "sweep job" in line]
    assert [line.split(",")[0] for line in jobs] == ["discor_platform: sweep job 1 of 2",
                                                     "discor_platform: sweep job 2 of 2"]
    assert "left" in jobs[1]
    evaluations = [line for line in said if "evaluation return" in line]
    assert len(evaluations) >= 4, out.stderr  # each run's first and last evaluation at least
    assert (any("step 0 of 300" in line for line in evaluations)
            and any("step 300 of 300" in line for line in evaluations))
