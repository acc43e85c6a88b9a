# A SLURM cluster through submitit: `navtuner sweep -m hydra/launcher=slurm ...`.
# One job per multirun combination; inside a job the sweep uses executor.n_jobs
# processes (0 = the job's cores). Set partition / account for your cluster,
# e.g. hydra.launcher.partition=gpu.
defaults:
  - submitit_slurm

timeout_min: 720
cpus_per_task: 8
mem_gb: 16
nodes: 1
tasks_per_node: 1
gpus_per_node: 0
array_parallelism: 64
submitit_folder: ${hydra.sweep.dir}/submitit/%j
