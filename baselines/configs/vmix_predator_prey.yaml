# approximate (algorithms.md §7.3): on-policy buffers unchanged for Predator-Prey
base: vmix
description: VMIX for Discrete PP (no agent id, t_max 1.05M; approximate)
params:
  obs_agent_id: false
  t_max: 1050000
  test_nepisode: 16
  test_interval: 10000
