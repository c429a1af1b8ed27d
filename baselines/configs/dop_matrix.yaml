# DOP on the one-step matrix games (algorithms.md §7.3)
base: dop
description: DOP for the matrix games (32 episodes per iteration, t_max 50k, no last action)
params:
  batch_size_run: 32
  t_max: 50000
  test_nepisode: 1
  test_interval: 1000
  obs_last_action: false
