# Mis-tuning study (issue 9 item 4): the matched tuning with every assumed white-noise level
# (per-sample std, white std, tick length) divided by 3 — a filter that trusts its sensors 3× too
# much. Priors and bias random walks stay matched (Tuning.scaled).
_target_: fusion_arch.tuning.TuningChoice
kind: matched
noise_factor: 0.3333333333333333
