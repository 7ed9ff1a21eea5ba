# SLURM through submitit (hydra-submitit-launcher; pip install 'discor_platform[slurm]').
# Copy this file for your cluster (e.g. conf/hydra/launcher/mycluster.yaml) and set the
# site values once; or override them per sweep: hydra.launcher.partition=gpu ...
# A sweep becomes one job array. Pre-emption / time limit: SLURM signals the job
# (USR2, signal_delay_s before the end), the run checkpoints, submitit requeues it and the
# requeued job resumes from the checkpoint. A job that raises is reported failed.
# runs_per_job > 1 packs several runs into one array task (run in turn; a requeue skips
# the finished ones), for sweeps of many short runs (hydra_plugins/discor_platform_launcher).
defaults:
  - discor_slurm

partition: null            # --partition
account: null              # --account
qos: null                  # --qos
constraint: null           # --constraint (e.g. a GPU type)
timeout_min: 240           # --time; requeues continue a run past it
cpus_per_task: 4
gpus_per_node: 0           # 1 for the Atari / MetaWorld presets on a GPU cluster
mem_gb: 16
tasks_per_node: 1
nodes: 1
array_parallelism: 64      # --array=...%64: at most this many tasks at once
signal_delay_s: 120        # checkpoint this long before the time limit
max_num_timeout: 20        # time-limit requeues allowed per job
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
additional_parameters: {}  # any other sbatch option, e.g. {mail-type: END}
runs_per_job: 1            # runs per array task (e.g. 50 for a tabular sweep)
wait: true                 # false: return once submitted; run the report later
