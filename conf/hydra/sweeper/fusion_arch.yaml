# Hydra's basic sweeper validating each swept value once, not every job, before launching
# (hydra_plugins/fusion_arch_sweeper: same sweep, same jobs, same order).
_target_: hydra_plugins.fusion_arch_sweeper.FusionArchSweeper
max_batch_size: null
params: null
