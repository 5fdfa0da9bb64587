# What one job may use of its machine (runner settings: they never change a result, and they are
# left out of the job's config hash, so changing them does not make a sweep "different").
# threads: BLAS threads of the job; null takes the launcher's CPUs per job
#   (hydra.launcher.cpus_per_task, SLURM_CPUS_PER_TASK, Ray's num_cpus, cores / joblib n_jobs).
# memory_budget_gb: peak memory of the job [GiB]; the Monte Carlo runs are processed in chunks
#   that fit it (results identical to one batch). null: half the machine's memory (its cgroup
#   limit if any) divided by the jobs the launcher runs at once.
threads: null
memory_budget_gb: null
