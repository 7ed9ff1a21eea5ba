"""The results record keeps each run's small files, without this machine's paths."""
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
    assert copied == sorted(f"{base}/{n}" for n in ("run.json", "eval.csv.gz", ".hydra/config.yaml", ".hydra/hydra.yaml"))
    import gzip

    assert gzip.decompress((dest / base / "eval.csv.gz").read_bytes()) == (run / "eval.csv").read_bytes()
    from discor_platform.analysis.collect import collect

    runs, skipped = collect([dest])  # the report reads the record as it reads runs
    assert len(runs) == 1 and not skipped and runs[0].eval["return_mean"].tolist() == [0.0, 1.0]
    hydra = (dest / base / ".hydra" / "hydra.yaml").read_text()
    assert str(tmp_path) not in hydra and f"cwd: .\n" in hydra and f"output_dir: results/runs/exp/{base}" in hydra


def test_a_compressed_report_writes_the_tidy_table_gzipped_and_byte_identical_twice(tmp_path):
    import pandas as pd

    from discor_platform.report import report

    make_run(tmp_path / "runs", seed=0)
    make_run(tmp_path / "runs", seed=1)
    out = tmp_path / "rec"
    report([tmp_path / "runs"], out, quiet=True, compress=True)
    first = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    assert not (out / "evaluations.csv").exists() and len(pd.read_csv(out / "evaluations.csv.gz")) == 4
    report([tmp_path / "runs"], out, quiet=True, compress=True)
    assert first == {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
