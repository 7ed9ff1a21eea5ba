"""The results record keeps each run's small files, without this machine's paths."""
from pathlib import Path

from discor_platform.analysis.record import record
from conftest import make_run


def test_record_copies_small_files_only_and_makes_paths_relative(tmp_path):
    root = tmp_path / "repo"
    run = make_run(root / "results" / "runs" / "exp")
    (run / ".hydra" / "hydra.yaml").write_text(f"runtime:\n  cwd: {root}\n  output_dir: {run}\n")
    (run / "checkpoints" / "step_10").mkdir(parents=True)
    (run / "checkpoints" / "step_10" / "state.pt").write_bytes(b"x" * 100)
    (run / "__main__.log").write_text("log")
    dest = tmp_path / "record"
    assert record(root / "results" / "runs" / "exp", dest, root) == 1
    copied = sorted(p.relative_to(dest).as_posix() for p in dest.rglob("*") if p.is_file())
    base = run.relative_to(root / "results" / "runs" / "exp").as_posix()
    assert copied == sorted(f"{base}/{n}"
                            for n in ("run.json", "eval.csv.xz", ".hydra/config.yaml", ".hydra/hydra.yaml"))
    import lzma

    # make_run's integral floats (0.0, 1.0) are kept exactly, as integers
    assert lzma.decompress((dest / base / "eval.csv.xz").read_bytes()).decode().splitlines()[1:] == [
        "0,pendulum,5,0,0,", "10,pendulum,5,1,0,"]
    from discor_platform.analysis.collect import collect

    runs, skipped = collect([dest])  # the report reads the record as it reads runs
    assert len(runs) == 1 and not skipped and runs[0].eval["return_mean"].tolist() == [0.0, 1.0]
    hydra = (dest / base / ".hydra" / "hydra.yaml").read_text()
    assert str(tmp_path) not in hydra and "cwd: .\n" in hydra and f"output_dir: results/runs/exp/{base}" in hydra
    # --finished leaves out a run that has not finished (a sweep stopped part-way)
    import json

    info = json.loads((run / "run.json").read_text())
    for status, copied in (("running", 0), ("finished", 1)):
        (run / "run.json").write_text(json.dumps({**info, "status": status}))
        assert record(root / "results" / "runs" / "exp", tmp_path / f"only_{status}", root,
                      finished_only=True) == copied


def test_a_compressed_report_writes_one_gzipped_table_per_env_byte_identical_twice(tmp_path):
    import pandas as pd

    from discor_platform.analysis.report import report

    make_run(tmp_path / "runs", seed=0)
    make_run(tmp_path / "runs", seed=1)
    out = tmp_path / "rec"
    report([tmp_path / "runs"], out, quiet=True, compress=True)
    first = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    shards = sorted(p.name for p in (out / "evaluations").iterdir())
    assert not (out / "evaluations.csv").exists() and shards == ["pendulum.csv.gz"], shards
    assert len(pd.read_csv(out / "evaluations" / "pendulum.csv.gz")) == 4
    report([tmp_path / "runs"], out, quiet=True, compress=True)
    assert first == {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}


def test_compact_csv_keeps_6_significant_digits_and_integral_columns_exactly():
    import lzma

    from discor_platform.analysis.record import compact_csv

    text = ("step,task,updates,q_mean,ratio\n"
            "1000001,mdp,,0.12345678901,1.0000004\n"
            "1000002,mdp,123456789,-98765.4321,\n")
    out = compact_csv(text)
    assert lzma.decompress(out).decode() == ("step,task,updates,q_mean,ratio\n"
                                             "1000001,mdp,,0.123457,1\n"
                                             "1000002,mdp,123456789,-98765.4,\n")
    assert compact_csv(lzma.decompress(out).decode()) == out  # applied to its own output: the same bytes
    torn = "step,q_mean\n1,0.5\n2,0.25,7,8\n"  # a line with too many fields: kept whole, for the reader
    assert lzma.decompress(compact_csv(torn)).decode() == torn


def test_compact_rewrites_an_older_record_in_place_and_reports_a_damaged_log(tmp_path, capsys):
    import gzip
    import lzma

    from discor_platform.analysis.collect import collect
    from discor_platform.analysis.record import main

    run = make_run(tmp_path / "runs", values=(0.333333333333, 2.0))
    (run / "eval.csv.gz").write_bytes(gzip.compress((run / "eval.csv").read_bytes()))
    (run / "eval.csv").unlink()
    (run / "train.csv.gz").write_bytes(b"not gzip")
    live = make_run(tmp_path / "runs", seed=1)  # a plain CSV is a live run's log: never touched
    before = (live / "eval.csv").read_bytes()
    assert main(["--compact", str(tmp_path / "runs")]) == 0
    assert not (run / "eval.csv.gz").exists()  # replaced by its .xz
    assert lzma.decompress((run / "eval.csv.xz").read_bytes()).decode().splitlines()[1].split(",")[3] == "0.333333"
    assert (run / "train.csv.gz").read_bytes() == b"not gzip"
    assert (live / "eval.csv").read_bytes() == before and not (live / "eval.csv.xz").exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "train.csv.gz left as it is" in err[0]
    (run / "train.csv.gz").unlink()
    runs, _ = collect([tmp_path / "runs"])  # the report reads the .xz
    assert sorted(r.eval["return_mean"].iloc[0] for r in runs) == [0.0, 0.333333]


RECORDED = ["tabular_exact/runs/cliffwalk/fqi-3ba794cb/seed0",   # FQI at alpha 0.1
            "gym_noisy/runs/halfcheetah/sac-b084403e/seed7215"]  # SAC


def _as_before_the_renames(run):
    """The run's .hydra files as a record made before the renames had them."""
    import yaml

    hydra = run / ".hydra"
    for name in ("overrides.yaml", "hydra.yaml"):
        path = hydra / name
        path.write_text(path.read_text().replace("algo.alpha=", "algo.soft_temperature=")
                        .replace("algo.alpha:", "algo.soft_temperature:"))
    config = yaml.safe_load((hydra / "config.yaml").read_text())
    algo = config["algo"]
    if algo["name"] == "fqi":
        algo["soft_temperature"] = algo.pop("alpha")
        algo.update(batch_size=128, replay_size=1_000_000, n_step=1, task_balanced=False, frame_slack=0.0625)
    else:
        algo["tau"] = algo.pop("target_update_rate")
    (hydra / "config.yaml").write_text(yaml.safe_dump(config))


def test_migrate_lets_recorded_runs_rerun_from_their_overrides(tmp_path):
    """A recorded run with the keys of before the renames, migrated, is the configuration its
    recorded overrides compose today: re-running them finds it finished. Before the migration
    the old key is refused."""
    import shutil

    import yaml

    from conftest import cli
    from discor_platform.config.history import migrate

    results = Path(__file__).resolve().parents[1] / "results"
    record = tmp_path / "record"
    for rel in RECORDED:
        shutil.copytree(results / rel, record / rel)
        _as_before_the_renames(record / rel)
    fqi = record / RECORDED[0]
    args = yaml.safe_load((fqi / ".hydra" / "overrides.yaml").read_text()) + ["hydra.mode=RUN", f"hydra.run.dir={fqi}"]
    assert "algo.soft_temperature=0.1" in args
    proc = cli(args, tmp_path, check=False)
    assert proc.returncode == 2 and "'algo.soft_temperature' is now 'algo.alpha'" in proc.stderr
    assert migrate(record) == 2
    config = yaml.safe_load((fqi / ".hydra" / "config.yaml").read_text())["algo"]
    assert config["alpha"] == 0.1 and "soft_temperature" not in config and "batch_size" not in config
    sac = yaml.safe_load((record / RECORDED[1] / ".hydra" / "config.yaml").read_text())["algo"]
    assert sac["target_update_rate"] == 0.005 and "tau" not in sac
    for rel in RECORDED:
        run = record / rel
        args = yaml.safe_load((run / ".hydra" / "overrides.yaml").read_text())
        out = cli(args + ["hydra.mode=RUN", f"hydra.run.dir={run}"], tmp_path).stdout
        assert "already finished, nothing to do" in out, rel
    assert migrate(record) == 0  # a second migration changes nothing


def test_migrate_records_the_tau_rule_a_run_ran_with(tmp_path):
    """A tabular DisCor run made before tau_rule existed ran with the mean-exponent rule: the
    migration writes that value and its override, and moves the run to the directory those
    overrides name, so re-running them finds it finished (under today's default, the paper's
    moving average, it is another configuration). An online DisCor run ran with the moving
    average: the key is written, nothing moves."""
    import shutil

    import yaml

    from conftest import cli
    from discor_platform.config.history import migrate

    results = Path(__file__).resolve().parents[1] / "results"
    migrated = "tabular_exact/runs/cliffwalk/fqi-86bcead8/seed0"  # the oracle at alpha 0.01, mean_exponent
    online = "gym/runs/halfcheetah"
    record = tmp_path / "record"
    old = record / "tabular_exact/runs/cliffwalk/fqi-8743094a/seed0"  # where it was before tau_rule
    shutil.copytree(results / migrated, old)
    for name in ("config.yaml", "overrides.yaml", "hydra.yaml"):  # as it was before the key existed
        path = old / ".hydra" / name
        text = path.read_text().replace("\n- algo.weighting.tau_rule=mean_exponent", "")
        text = (text.replace("\n    - algo.weighting.tau_rule=mean_exponent", "")
                .replace("    tau_rule: mean_exponent\n", ""))
        path.write_text(text.replace("fqi-86bcead8", "fqi-8743094a"))
    assert "tau_rule" not in (old / ".hydra" / "config.yaml").read_text()
    args = yaml.safe_load((old / ".hydra" / "overrides.yaml").read_text()) + ["hydra.mode=RUN"]
    proc = cli(args + [f"hydra.run.dir={old}"], tmp_path, check=False)
    assert proc.returncode == 2 and "tau_rule: 'mean_exponent' -> 'moving_average'" in proc.stderr
    discor = next((results / online).glob("discor_sac-*/seed*"))
    shutil.copytree(discor, record / online / discor.parent.name / discor.name)
    config = record / online / discor.parent.name / discor.name / ".hydra" / "config.yaml"
    config.write_text(config.read_text().replace("    tau_rule: moving_average\n", ""))
    assert migrate(record) == 2
    assert not old.exists() and (record / migrated / "run.json").is_file()
    assert (yaml.safe_load((record / migrated / ".hydra" / "config.yaml").read_text())["algo"]["weighting"]["tau_rule"]
            == "mean_exponent")
    args = yaml.safe_load((record / migrated / ".hydra" / "overrides.yaml").read_text())
    assert args[-1] == "algo.weighting.tau_rule=mean_exponent"
    out = cli(args + ["hydra.mode=RUN", f"hydra.run.dir={record / migrated}"], tmp_path).stdout
    assert "already finished, nothing to do" in out
    assert yaml.safe_load(config.read_text())["algo"]["weighting"]["tau_rule"] == "moving_average"
    assert "tau_rule" not in (config.parent / "overrides.yaml").read_text()
    from discor_platform.rundir import run_dir_name  # the moved run's name is its overrides' today
    saved = yaml.safe_load((record / migrated / ".hydra" / "hydra.yaml").read_text())["hydra"]
    assert saved["runtime"]["output_dir"].endswith("fqi-86bcead8/seed0")
    assert Path(run_dir_name(saved["runtime"]["choices"], saved["overrides"]["task"], 0)).parent.name == "fqi-86bcead8"
    assert migrate(record) == 0


def test_the_sharded_tidy_table_reads_back_as_the_plain_one(tmp_path):
    import pandas as pd

    from discor_platform.analysis.tidy_file import read_evaluations, shard_name
    from discor_platform.analysis.report import report

    make_run(tmp_path / "runs", env="pendulum", seed=0, values=(0.0, 1.0))
    make_run(tmp_path / "runs", env="hopper", seed=0, values=(2.0, 3.0, 5.0))
    plain, shards = tmp_path / "plain", tmp_path / "shards"
    report([tmp_path / "runs"], plain, quiet=True)
    report([tmp_path / "runs"], shards, quiet=True, compress=True)
    assert sorted(p.name for p in (shards / "evaluations").iterdir()) == ["hopper.csv.gz", "pendulum.csv.gz"]
    key = ["env", "seed", "step"]
    a = pd.read_csv(plain / "evaluations.csv").sort_values(key, ignore_index=True)
    b = read_evaluations(shards).sort_values(key, ignore_index=True)
    assert list(b["return_mean"]) == [2.0, 3.0, 5.0, 0.0, 1.0]  # hopper's three, then pendulum's two
    pd.testing.assert_frame_equal(a, b, check_dtype=False)
    # a plain report written over a compressed one (and back) leaves one form only
    report([tmp_path / "runs"], shards, quiet=True)
    assert (shards / "evaluations.csv").is_file() and not (shards / "evaluations").exists()
    assert shard_name("ALE/Pong-v5") == "ALE_Pong-v5.csv.gz"
