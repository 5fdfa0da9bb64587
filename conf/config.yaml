# fusion_arch main configuration (Hydra 1.3). Compose a job from one option per group:
#   fusion-arch scenario=umbmark_ccw sensors=mems_modern mc.runs=100 mc.seed=7
defaults:
  - scenario: paper_corridor
  - sensors: mems_2012
  - scheme: indirect_feedback
  # what the filter assumes about its sensors (conf/tuning/): matched to the sensor grade by
  # default; tuning=identified estimates it from a recorded log; scaled_third / scaled_x3 mis-tune
  - tuning: matched
  # a recorded log instead of a simulation: dataset=librsf_indoor_uwb (scored against its reference)
  - dataset: null
  - gating: field_strength
  - filter: default
  - mc: default
  # readings no robot can produce are removed before the scheme (conf/plausibility/)
  - plausibility: default
  # injected sensor faults (stuck, spike) after the simulation (conf/faults/); none by default
  - faults: none
  # what a job may use of its machine: BLAS threads, memory budget (runner settings)
  - job: default
  # one (dataset, filter rate) case of experiment=real_logs (conf/real_log/); none by default
  - real_log: null
  - _self_
  # studies: conf/experiment/<name>.yaml (# @package _global_), e.g. experiment=paper_reproduction
  - experiment: null
  # every job logs into its own folder (job.log), whatever the launcher
  - override hydra/job_logging: fusion_arch
  # Hydra's basic sweeper, validating each swept value once before launching, not every job
  - override hydra/sweeper: fusion_arch

# What the job does.
#   compare (default): simulate K = mc.runs runs, run the scheme, score it, and write
#     results.parquet, meta.json and series.npz into the job's output folder (output.dir, default
#     Hydra's job folder); output.trajectories=tum also writes TUM files per run for evo.
#   simulate: generate the SensorLog only, print its summary and save it to output.log (relative
#     paths resolve against the job's output folder).
#   identify: estimate the noise of a recorded log (dataset=…) and write it as an editable tuning
#     YAML to output.tuning; read it back with tuning=file tuning.path=….
task: compare

#   output.overwrite=true: replace an existing output.log, or a sweep folder (hydra.sweep.dir)
#     that holds a different sweep; without it both are refused.
# Scoring against a recorded log's reference (fusion_arch/metrics/reference.py, evo's definitions):
#   metrics.align: none | first_pose | se2 | auto. se2 = least-squares rotation + translation
#   (Umeyama, as evo_ape --align); first_pose = the first poses made equal (evo_ape --align_origin);
#   auto = se2 for a reference in an external frame (GPS, motion capture), none for one in the
#   log's odometry frame. The alignment used is recorded in meta.json. Simulated truth is never
#   aligned (it shares the estimate's frame).
#   metrics.against (simulations): truth (default) | reference — score against the grade's
#   simulated reference sensor (sensors.reference, e.g. GPS) as a recorded log is scored against
#   its GPS, SE(2)-aligned under metrics.align=auto; truth-only metrics (NEES, …) are then NaN.
metrics:
  align: auto
  against: truth

output:
  dir: null
  log: sensorlog.npz
  tuning: tuning.yaml
  trajectories: null
  overwrite: false

# Full tracebacks of user errors too (also: environment variable FUSION_ARCH_DEBUG=1).
debug: false

hydra:
  # the sweep's job list and folder guard, and the summary of failed jobs (fusion_arch/sweep.py)
  callbacks:
    fusion_arch:
      _target_: fusion_arch.sweep.SweepCallback
  job:
    chdir: false
  run:
    dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweep:
    dir: multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}
