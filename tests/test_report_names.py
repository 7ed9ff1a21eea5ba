"""The report's names for configurations: each configuration's command without its seed, the
experiment and run-directory hash in its name, and seeds pooled under one env label."""
import pandas as pd

from conftest import make_run
from discor_platform.analysis.collect import collect


def test_summary_table_shows_each_configurations_command_without_its_seed(tmp_path):
    from discor_platform.analysis.summary_table import setup, to_html

    for s in (0, 1):
        run = make_run(tmp_path / "runs", env="pendulum", algo="sac", seed=s)
        (run / ".hydra" / "overrides.yaml").write_text(f"- env=pendulum\n- seed={s}\n- algo.batch_size=64\n")
    runs, _ = collect([tmp_path / "runs"])
    how = setup(runs)
    assert list(how) == [("pendulum", "sac")]
    assert how[("pendulum", "sac")] == {"command": "python -m discor_platform env=pendulum algo.batch_size=64",
                                        "seeds": [0, 1], "budget": "100 environment steps", "network": "—"}
    summ = pd.DataFrame([{"env": "pendulum", "config": "sac", "n_seeds": 1, "mean": -150.0, "ci_low": -150.0,
                          "ci_high": -150.0, "iqm": -150.0, "partial_runs": 0}])
    page = to_html(summ, "return_mean", how)
    assert "(n = 1, no interval)" in page and "algo.batch_size=64" in page and "seed=" not in page
    assert "Pendulum: a random policy scores about -1200 to -1500" in page


def _edit_config(run, **changes):
    """Set dotted keys of a made run's saved config.yaml."""
    import yaml

    cfg = yaml.safe_load((run / ".hydra" / "config.yaml").read_text())
    for key, value in changes.items():
        *parents, leaf = key.split(".")
        node = cfg
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    (run / ".hydra" / "config.yaml").write_text(yaml.safe_dump(cfg))


def test_configuration_names_carry_the_experiment_and_the_run_directory_hash(tmp_path):
    import shutil


    from discor_platform.analysis.collect import config_names

    _edit_config(make_run(tmp_path / "a", seed=0), experiment="gym")
    make_run(tmp_path / "b", seed=0)  # experiment "synthetic"
    runs, _ = collect([tmp_path / "a", tmp_path / "b"])
    assert sorted(config_names(runs).values()) == ["gym: sac", "synthetic: sac"]
    # More than four differences: the name ends with the hash of the run directory's name.
    for i, digest in enumerate(("1234abcd", "89abcdef")):
        run = make_run(tmp_path / "c" / str(i), seed=0)
        _edit_config(run, **{f"algo.k{j}": i for j in range(5)})
        target = run.parent.parent / f"sac-{digest}" / "seed0"
        target.parent.mkdir()
        shutil.move(run, target)
    runs, _ = collect([tmp_path / "c"])
    names = sorted(config_names(runs).values())
    assert [n.rsplit(" #", 1)[1] for n in names] == ["1234abcd]", "89abcdef]"], names
    assert names[0].startswith("sac [algo.k0=0, algo.k1=0, algo.k2=0, algo.k3=0, ...")


def test_seeds_run_before_and_after_the_task_was_named_pool_under_one_env_label(tmp_path):
    import json

    old, new = make_run(tmp_path / "a", env="mt1", seed=0), make_run(tmp_path / "b", env="mt1", seed=1)
    for run in (old, new):
        (run / ".hydra" / "overrides.yaml").write_text("- env=mt1\n- env.task=door-open-v3\n")
    info = json.loads((new / "run.json").read_text())
    (new / "run.json").write_text(json.dumps({**info, "env": "mt1-door-open-v3"}))  # as a run writes it now
    runs, _ = collect([tmp_path])
    assert {r.label["env"] for r in runs} == {"mt1-door-open-v3"} and len({r.config_id for r in runs}) == 1


def test_names_say_the_experiment_of_each_and_stay_unique_when_directory_hashes_are_shared(tmp_path):
    import shutil


    from discor_platform.analysis.collect import config_names

    _edit_config(make_run(tmp_path / "a", seed=0), experiment=None)
    make_run(tmp_path / "b", seed=0)
    runs, _ = collect([tmp_path / "a", tmp_path / "b"])
    assert sorted(config_names(runs).values()) == ["default: sac", "synthetic: sac"]
    for i in range(2):  # two configurations (five keys apart) in directories of one hash
        run = make_run(tmp_path / "c" / str(i), seed=0)
        _edit_config(run, **{f"k{j}": i for j in range(5)})
        target = tmp_path / "c" / str(i) / "pendulum" / "sac-1234abcd" / "seed0"
        target.parent.mkdir(parents=True)
        shutil.move(run, target)
    runs, _ = collect([tmp_path / "c"])
    names = config_names(runs)
    assert len(set(names.values())) == 2 and all("#1234abcd/" in n for n in names.values()), names
    # the same overrides on two envs are one design: one name (one colour, pooled by rliable's aggregates)
    for env in ("alpha", "beta"):
        run = make_run(tmp_path / "d" / env, env=env, seed=0)
        _edit_config(run, **{f"k{j}": 1 for j in range(5)})
        target = tmp_path / "d" / env / env / "sac-89abcdef" / "seed0"
        target.parent.mkdir(parents=True)
        shutil.move(run, target)
    make_run(tmp_path / "d" / "alpha2", env="alpha", seed=0)  # a sibling, so that the keys differ
    make_run(tmp_path / "d" / "beta2", env="beta", seed=0)
    runs, _ = collect([tmp_path / "d"])
    named = {r.label["env"]: config_names(runs)[r.config_id] for r in runs if "89abcdef" in str(r.path)}
    assert named["alpha"] == named["beta"] and named["alpha"].endswith("#89abcdef]"), named
