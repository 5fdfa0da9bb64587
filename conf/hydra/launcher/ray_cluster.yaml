# Ray on an existing cluster: `hydra/launcher=ray_cluster` joins the cluster this machine is part
# of (`ray start --head` or `ray start --address=…` beforehand: address "auto"), or another one
# with hydra.launcher.ray.init.address=ray://<head>:10001. Each job asks for
# hydra.launcher.ray.remote.num_cpus CPUs and uses as many BLAS threads. The sweep folder must be
# on a filesystem every node sees.
defaults:
  - ray

ray:
  init:
    address: auto
  remote:
    num_cpus: 1
