"""SAC learns Pendulum. Budget and threshold: the quickstart preset (6000 env steps,
128x128 networks); measured final evaluation returns for seeds 0-9 on this 2-core CPU:
-169, -217, -124, -176, -207, -97, -124, -173, -122, -194 (10 of 10), all
far above the -400 threshold (a random policy scores about -1200 to -1500)."""
import csv

from conftest import cli, run_dirs


def test_sac_learns_pendulum(workdir):
    cli(["experiment=quickstart", "seed=3", "trainer.progress_bar=false"], workdir, timeout=600)
    (run_dir,) = run_dirs(workdir)
    with open(run_dir / "eval.csv") as f:
        rows = list(csv.DictReader(f))
    first, last = float(rows[0]["return_mean"]), float(rows[-1]["return_mean"])
    assert int(rows[-1]["step"]) == 6000
    assert last > -400.0, f"final evaluation return {last:.1f} (first {first:.1f})"
