"""conf/ ships inside the package, so a regular (non-editable) install runs."""
import os
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_every_conf_folder_is_a_listed_package():
    packages = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    for d in [ROOT / "conf", *(p for p in (ROOT / "conf").rglob("*") if p.is_dir())]:
        name = "discor_platform." + ".".join(d.relative_to(ROOT).parts)
        assert name in packages, f"{name} missing from [tool.setuptools] packages in pyproject.toml"


def test_every_python_package_is_listed():
    packages = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    for init in (ROOT / "discor_platform").rglob("__init__.py"):
        name = ".".join(init.parent.relative_to(ROOT).parts)
        assert name in packages, f"{name} missing from [tool.setuptools] packages in pyproject.toml"


def test_wheel_contains_the_config_tree_and_runs_from_it(tmp_path):
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w",
                    str(tmp_path), str(ROOT)], check=True, capture_output=True)
    (wheel,) = tmp_path.glob("*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    shipped = {str(p.relative_to(ROOT / "conf")) for p in (ROOT / "conf").rglob("*.yaml")}
    assert {f"discor_platform/conf/{s}" for s in shipped} <= names
    target = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(target)
    env = dict(os.environ, PYTHONPATH=str(target))
    out = subprocess.run([sys.executable, "-m", "discor_platform", "--help"], cwd=tmp_path, env=env,
                         capture_output=True, text=True, check=True).stdout
    assert "hammer" in out
    src = subprocess.run([sys.executable, "-c", "import discor_platform.__main__ as m; print(m.config_dir())"],
                         cwd=tmp_path, env=env, capture_output=True, text=True, check=True).stdout
    assert src.strip().startswith(str(target))


def test_every_launcher_of_the_tree_comes_with_a_plain_install_or_names_its_extra():
    """hydra/launcher=local_parallel (the README's parallel local sweep) needs joblib's launcher:
    a plain `pip install -e .` must bring it; SLURM's submitit comes with the slurm extra."""
    import re

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    plain = {re.split(r"[<>=\[ ]", d)[0] for d in project["dependencies"]}
    extras = {name: {re.split(r"[<>=\[ ]", d)[0] for d in deps}
              for name, deps in project["optional-dependencies"].items()}
    needs = {"joblib": "hydra-joblib-launcher", "discor_slurm": "hydra-submitit-launcher"}
    for yaml_file in (ROOT / "conf" / "hydra" / "launcher").glob("*.yaml"):
        text = yaml_file.read_text()
        for base, package in needs.items():
            if re.search(rf"^\s*-\s*{base}\s*$", text, re.M):
                where = "plain" if package in plain else next((n for n, d in extras.items() if package in d), None)
                expected = "slurm" if base == "discor_slurm" else "plain"
                assert where == expected, f"{yaml_file.name} builds on {base} ({package}): in {where}, not {expected}"
