# Mis-tuning study (issue 9 item 4): the matched tuning with every assumed white-noise level
# multiplied by 3 — a filter that trusts its sensors 3× too little (Tuning.scaled).
_target_: fusion_arch.tuning.TuningChoice
kind: matched
noise_factor: 3.0
