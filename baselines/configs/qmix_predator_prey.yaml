# QMIX on Discrete Predator-Prey (the reference's shipped file; algorithms.md §7.1, §7.3)
base: qmix
description: QMIX for Discrete PP (buffer 1000, lambda 0.5, no agent id, t_max 1.05M)
params:
  buffer_size: 1000
  td_lambda: 0.5
  obs_agent_id: false
  t_max: 1050000
  test_nepisode: 16
  test_interval: 10000
