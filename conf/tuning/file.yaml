# A tuning YAML (written by task=identify, or by hand): tuning=file tuning.path=F.yaml.
_target_: fusion_arch.tuning.TuningChoice
kind: file
path: ???          # the tuning YAML
noise_factor: 1.0
