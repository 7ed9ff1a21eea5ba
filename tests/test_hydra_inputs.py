"""Hydra-level inputs get the platform's one-line refusal, never Hydra's traceback: a run
directory that cannot be made, and the SLURM launcher without its extra (which must also
leave every other command silent)."""
import os
import site
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import TINY, cli

ROOT = Path(__file__).resolve().parents[1]


def _refused(proc, *needles):
    assert proc.returncode == 2, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert all(n in lines[0] for n in needles), lines[0]


def test_run_dir_at_a_file_or_under_proc_is_one_line_and_writes_nothing(workdir):
    (workdir / "taken").write_text("x")
    before = sorted(p.name for p in workdir.iterdir())
    for path, why in ((workdir / "taken", "it is a file"), (workdir / "taken" / "sub", "is a file"),
                      (Path("/proc/discor_run"), "kernel file system")):
        _refused(cli(TINY + [f"hydra.run.dir={path}"], workdir, check=False), "hydra.run.dir", str(path), why)
    assert sorted(p.name for p in workdir.iterdir()) == before


@pytest.mark.parametrize("override, needles", [
    ("hydra/launcher=kubernetes", ["unknown hydra/launcher 'kubernetes'", "local_parallel", "slurm"]),
    ("hydra/job_logging=stdoutt", ["did you mean 'stdout'?"]),
])
def test_an_unknown_hydra_group_option_is_one_line_and_writes_nothing(workdir, override, needles):
    _refused(cli(TINY + [override], workdir, check=False), *needles)
    assert list(workdir.iterdir()) == []


def test_run_dir_on_a_read_only_file_system_is_one_line(workdir, tmp_path):
    mnt = tmp_path / "ro"
    mnt.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=1m", "tmpfs", str(mnt)], capture_output=True).returncode:
        pytest.skip("cannot mount a read-only tmpfs here (needs root)")
    try:
        _refused(cli(TINY + [f"hydra.run.dir={mnt}/run"], workdir, check=False), "read-only file system")
    finally:
        subprocess.run(["umount", str(mnt)], check=False)


def _without_slurm_extra(tmp_path: Path) -> dict:
    """An environment whose site-packages lack hydra-submitit-launcher: the installed packages
    seen through links, hydra_plugins without its submitit part, the checkout on the path."""
    view = tmp_path / "site"
    (view / "hydra_plugins").mkdir(parents=True)
    for sp in site.getsitepackages():
        for entry in Path(sp).iterdir():
            if entry.name == "hydra_plugins":
                for plugin in entry.iterdir():
                    if plugin.name != "hydra_submitit_launcher" and not (view / "hydra_plugins" / plugin.name).exists():
                        (view / "hydra_plugins" / plugin.name).symlink_to(plugin)
            elif not (view / entry.name).exists() and not entry.name.endswith(".pth"):
                (view / entry.name).symlink_to(entry)
    return dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), str(view)]), PYTHONNOUSERSITE="1")


def test_without_the_slurm_extra_commands_are_silent_and_slurm_says_how_to_install(tmp_path):
    env = _without_slurm_extra(tmp_path)
    check = subprocess.run([sys.executable, "-S", "-c", "import importlib.util as u; "
                            "print(u.find_spec('hydra_plugins.hydra_submitit_launcher'))"],
                           env=env, capture_output=True, text=True, check=True)
    assert check.stdout.strip() == "None"  # the simulation holds
    run = subprocess.run([sys.executable, "-S", "-m", "discor_platform", *TINY, "trainer.total_steps=10",
                          "trainer.warmup_steps=5", "trainer.eval_every=10", "trainer.checkpoint_every=10"],
                         cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert "Error importing" not in run.stderr and "Plugin is incompatible" not in run.stderr, run.stderr
    slurm = subprocess.run([sys.executable, "-S", "-m", "discor_platform", "-m", "hydra/launcher=slurm", "seed=0,1"],
                           cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    _refused(slurm, "hydra/launcher=slurm", 'pip install -e ".[slurm]"')


def test_a_folder_that_is_not_a_run_directory_is_refused_and_left_as_it_was(workdir):
    folder = workdir / "notes"
    folder.mkdir()
    (folder / "paper.txt").write_text("mine")
    _refused(cli(TINY + [f"hydra.run.dir={folder}"], workdir, check=False), "is not a discor_platform run directory")
    assert sorted(p.name for p in folder.iterdir()) == ["paper.txt"]  # not even Hydra's job log


def test_flags_may_come_after_overrides(workdir):
    """Hydra's parser refuses `overrides -m overrides` with its usage text; ours takes it."""
    _refused(cli(TINY + ["-m", "algo=sac,sacc"], workdir, check=False), "unknown algo 'sacc'", "valid choices")
    shown = cli(TINY + ["algo=discor_sac", "--cfg", "job", "seed=11"], workdir)
    assert "seed: 11" in shown.stdout and "name: discor" in shown.stdout and list(workdir.iterdir()) == []
