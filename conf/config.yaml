# Root of the Hydra tree. `python -m discor_platform --help` lists every group.
defaults:
  - run_schema
  - algo: sac
  - env: pendulum
  - trainer: default
  - logger: csv
  # mode=exact: algo=fqi with trainer=exact (exact FQI on a tabular MDP) as one choice
  - optional mode: null
  # An env's settings for one algorithm (env=cartpole algo=dqn: a tuned zoo's), where it has
  # them: after both, before a preset and the command line, which may override them.
  - optional protocol/env_algo@_global_: ${env}_${algo}
  # Before the experiment: a preset may set seed, threads, ... too.
  - _self_
  - optional experiment: null
  # The batch (and replay size) of experiment=smoke and +debug=smoke, only for the agents that
  # have a replay (trainer=default; exact FQI has neither key)
  - optional protocol/smoke_batch@_global_: ${oc.select:experiment,none}_${trainer}
  - optional protocol/smoke_replay@_global_: ${oc.select:debug,none}_${trainer}
  # Job log lines go to the terminal, not to a file in the run directory: a refused command
  # (a foreign directory, a finished run) leaves every directory as it was.
  - override hydra/job_logging: stdout

seed: 0
device: cpu
# fp32 | bf16: the hidden layers' matmuls in bf16 autocast (3-6x faster on AMX CPUs and GPUs)
precision: fp32
# torch.compile the SAC update (optional; see README, Speed)
compile: false
threads: 0
deterministic: true

hydra:
  job:
    chdir: false
  callbacks:
    # A sweep ends with the report (tables, figures, dashboard) of its own runs.
    report:
      _target_: discor_platform.analysis.callback.ReportOnMultirunEnd
  # The platform writes .hydra/ itself, after checking that the run directory belongs
  # to this configuration: Hydra's own copy would overwrite a finished run's record.
  output_subdir: null
  run:
    # A pure function of the configuration, so the same command resumes the same run.
    dir: ${discor_run_dir:${hydra:runtime.choices},${hydra:overrides.task},${seed},${seeds}}
  sweep:
    dir: results/sweeps/${now:%Y-%m-%d_%H-%M-%S}
    # Absolute, so every job of a sweep lands in the same directory a single run uses.
    subdir: ${discor_run_dir:${hydra:runtime.choices},${hydra:overrides.task},${seed},${seeds}}
