# approximate (algorithms.md §7.3): the paper states 1000-episode buffers for Predator-Prey
base: dop
description: DOP for Discrete PP (off-policy buffer 1000, no agent id, t_max 1.05M; approximate)
params:
  off_buffer_size: 1000
  obs_agent_id: false
  t_max: 1050000
  test_nepisode: 16
  test_interval: 10000
