# A SensorLog saved by `fusion-arch task=simulate output.log=F.npz` (or SensorLog.save):
#   fusion-arch dataset=sensorlog dataset.path=F.npz scheme=indirect_feedback
# The log's own truth, if it has one, scores the estimate (like a simulation).
name: sensorlog   # the results' scenario key
_target_: fusion_arch.experiment.load_sensorlog
path: ???
