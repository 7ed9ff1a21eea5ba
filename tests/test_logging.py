"""run.json contents, wandb offline with a stable run id, and no secrets in anything written."""
import json

import pytest

from conftest import TINY, cli, run_dirs

SECRET = "wandb-secret-key-0123456789abcdef0123456789"


def test_run_json_records_the_run(workdir):
    cli(TINY + ["trainer.total_steps=200"], workdir)
    (run_dir,) = run_dirs(workdir)
    info = json.loads((run_dir / "run.json").read_text())
    assert info["status"] == "finished" and info["env"] == "pendulum" and info["algo"] == "sac" and info["seed"] == 0
    for pkg in ("torch", "gymnasium", "metaworld", "ale-py", "hydra-core"):
        assert pkg in info["versions"]
    assert {"start_time", "end_time", "host", "git", "slurm_job_id"} <= set(info)
    # which CPU made it: read back from /proc/cpuinfo and torch by independent calls
    import torch
    cpu = info["cpu"]
    assert cpu["torch_cpu_capability"] == torch.backends.cpu.get_cpu_capability()
    model = next((ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo") if ln.startswith("model name")), None)
    assert cpu["model"] == model and cpu["logical_cpus"] >= 1
    flags = set(next(ln for ln in open("/proc/cpuinfo") if ln.startswith("flags")).split(":", 1)[1].split())
    assert set(cpu["isa_flags"]) == flags & {"avx2", "fma", "avx512f", "avx512_vnni", "avx512_bf16",
                                              "amx_tile", "amx_bf16", "amx_int8"}
    for key in ("blas", "onednn"):  # None where this torch build has none
        assert cpu[key] is None or cpu[key] in torch.__config__.show()
    assert "cpu_resumed_on" not in info
    assert (run_dir / ".hydra" / "config.yaml").exists() and (run_dir / ".hydra" / "overrides.yaml").exists()
    header = (run_dir / "eval.csv").read_text().splitlines()[0]
    # the evaluation's columns, then the Monte-Carlo error check's (SAC: no error model)
    assert header == ("step,task,episodes,return_mean,return_std,success_rate,"
                      "mc_return_to_go_mean,mc_q_abs_error")
    train_header = (run_dir / "train.csv").read_text().splitlines()[0].split(",")
    assert {"step", "critic_loss", "actor_loss", "alpha", "q_mean", "updates_per_s",
            "env_steps_per_s"} <= set(train_header)


def test_wandb_offline_keeps_run_id_and_writes_no_secret(workdir):
    pytest.importorskip("wandb", reason="the wandb extra is not installed")
    args = TINY + ["logger=wandb", "trainer.total_steps=200"]
    cli(args, workdir, env={"WANDB_API_KEY": SECRET, "MY_TOKEN": SECRET})
    (run_dir,) = run_dirs(workdir)
    run_id = json.loads((run_dir / "run.json").read_text())["wandb_run_id"]
    assert list((run_dir / "wandb").glob(f"offline-run-*-{run_id}"))
    for path in run_dir.rglob("*"):
        if path.is_file():
            assert SECRET.encode() not in path.read_bytes(), f"secret leaked into {path}"


def test_a_run_shorter_than_the_log_period_keeps_its_training_log(workdir):
    cli(TINY + ["algo=discor_sac", "trainer.total_steps=250", "trainer.log_every=1000"], workdir)
    (run_dir,) = run_dirs(workdir)
    lines = (run_dir / "train.csv").read_text().splitlines()
    header = lines[0].split(",")
    assert len(lines) == 2 and lines[1].split(",")[0] == "250"  # one row: the run's last, partial window
    assert {"critic_loss", "discor_tau1", "weight_ess"} <= set(header)
    assert json.loads((run_dir / "run.json").read_text())["discor_next_actions"] == "independent"


def test_fused_discor_sac_with_a_shared_next_action_runs_and_says_so(workdir):
    cli(TINY + ["algo=discor_sac", "algo.weighting.next_actions=shared", "seeds=2", "trainer.total_steps=250"],
        workdir)
    runs = run_dirs(workdir)
    assert len(runs) == 2
    for run_dir in runs:
        assert json.loads((run_dir / "run.json").read_text())["discor_next_actions"] == "shared"
        rows = (run_dir / "train.csv").read_text().splitlines()
        assert len(rows) >= 2 and "discor_tau1" in rows[0]


def test_run_json_names_the_cpu_of_the_first_start_and_any_other_it_resumed_on(tmp_path, monkeypatch):
    """A resume on the same CPU kind (another core count included) adds nothing; on another kind it is
    listed; a run recorded before the field existed is not given the resuming machine's CPU."""
    from discor_platform.logging import metadata

    cfg = type("C", (), {"experiment": "e", "seed": 0, "algo": {}})()
    here = {"model": "A", "logical_cpus": 2, "torch_cpu_capability": "AVX2"}
    monkeypatch.setattr(metadata, "cpu_info", lambda: dict(here))
    info = metadata.RunInfo(tmp_path / "run.json")
    info.start(cfg, {})
    assert info.data["cpu"] == here and "cpu_resumed_on" not in info.data
    monkeypatch.setattr(metadata, "cpu_info", lambda: {**here, "logical_cpus": 16})
    info.start(cfg, {})
    assert "cpu_resumed_on" not in info.data
    other = {"model": "B", "logical_cpus": 2, "torch_cpu_capability": "AVX512"}
    monkeypatch.setattr(metadata, "cpu_info", lambda: dict(other))
    info.start(cfg, {})
    info.start(cfg, {})
    assert info.data["cpu"] == here and info.data["cpu_resumed_on"] == [other]
    old = tmp_path / "old.json"
    old.write_text(json.dumps({"status": "stopped", "starts": 1}))
    resumed = metadata.RunInfo(old)
    resumed.start(cfg, {})
    assert "cpu" not in resumed.data and resumed.data["cpu_resumed_on"] == [other]


def test_a_log_whose_header_is_not_utf8_is_refused_in_one_line_and_kept(tmp_path):
    from discor_platform.config.errors import ConfigError
    from discor_platform.run_contract import check_contract

    (tmp_path / "run.json").write_text("{}")
    path = tmp_path / "eval.csv"
    path.write_bytes(b"st\xffep,return_mean\n0,1.5\n")
    with pytest.raises(ConfigError, match=r"damaged: eval.csv's header line has a byte that is not UTF-8"):
        check_contract(tmp_path)
    assert path.read_bytes() == b"st\xffep,return_mean\n0,1.5\n"  # nothing lost


def test_a_row_with_a_byte_that_is_not_utf8_is_dropped_on_resume_with_a_warning(tmp_path, capsys):
    from discor_platform.logging.csv_sink import CSVSink

    path = tmp_path / "eval.csv"
    path.write_bytes(b"step,return_mean\r\n0,1.5\r\n1,2\xff5\r\n2,3.5\r\n")  # csv's line ends, as logged
    CSVSink(path).truncate_after(5)
    assert path.read_bytes() == b"step,return_mean\r\n0,1.5\r\n2,3.5\r\n"
    assert "line 3: dropped on resume (a byte that is not UTF-8)" in capsys.readouterr().err
