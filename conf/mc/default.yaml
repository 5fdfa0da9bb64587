# Monte Carlo: K runs share one sensor timetable; run r draws from its own generator
# derived from (seed, r, component), so results are bit-identical for the same seed.
runs: 1
seed: 2012
# first_run: index of the job's first run; the job simulates runs first_run … first_run + runs − 1,
# so a large study can be split into jobs (first_run=0,100,…) whose rows equal one big job's.
first_run: 0
