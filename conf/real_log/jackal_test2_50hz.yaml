# @package _global_
# One case of experiment=real_logs: dataset=jackal_test2 at filter.rate_hz=50. The cases are listed
# one per file because the logs allow different filter rates (a sweep's product cannot say so).
defaults:
  - override /dataset: jackal_test2

filter:
  rate_hz: 50
