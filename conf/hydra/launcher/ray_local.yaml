# Ray on this machine: `hydra/launcher=ray_local` starts a local Ray instance with every core
# (ray.init.num_cpus: null) and runs one job per CPU, each with one BLAS thread
# (fusion_arch/job_resources.py reads ray.remote.num_cpus).
defaults:
  - ray

ray:
  init:
    address: null
    num_cpus: null
    include_dashboard: false
  remote:
    num_cpus: 1
