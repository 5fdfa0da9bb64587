# No injected faults (the default).
_target_: fusion_arch.faults.FaultInjection
name: none
events: []
