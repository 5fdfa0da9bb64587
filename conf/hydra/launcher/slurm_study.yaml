# SLURM for a study: `hydra/launcher=slurm_study hydra.launcher.partition=<partition>`.
# One SLURM job per Hydra job, 12 h limit (submitit's default of 60 min kills long studies),
# 2 CPUs (= BLAS threads of the job) and 8 GB each; the job's memory budget for its Monte Carlo
# chunks is 80 % of mem_gb. submitit runs the jobs with the same Python (the venv you submit
# from), so the venv and hydra.sweep.dir must be on a filesystem the nodes share; add what the
# nodes need first with hydra.launcher.setup (e.g. '["module load python/3.11"]'). submitit's
# own logs land in <sweep dir>/.submitit/<job id>/, each job's log in its folder (job.log).
defaults:
  - submitit_slurm

timeout_min: 720
cpus_per_task: 2
mem_gb: 8
tasks_per_node: 1
nodes: 1
array_parallelism: 256
