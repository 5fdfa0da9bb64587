# No plausibility checks: every reading reaches the scheme.
_target_: fusion_arch.plausibility.PlausibilityCheck
name: none
limits: {}
