# What the filter assumes (the tuning), matched to the simulated sensor grade's own noise figures
# (fusion_arch.tuning.matched_tuning): the matched filter of a simulation study. On a recorded log
# this is the grade given by sensors=… (mems_2012 by default), not the robot's: use
# tuning=identified there.
_target_: fusion_arch.tuning.TuningChoice
kind: matched
noise_factor: 1.0   # every white-noise level times this (dimensionless)
