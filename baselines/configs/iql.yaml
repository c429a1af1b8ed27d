# IQL with recurrent agents and double-Q (algorithms.md §7.1)
algo: iql
description: IQL (Adam 5e-4, batch 32 / buffer 5000, one-step targets, eps anneal 100k)
params:
  optimizer: adam
  lr: 0.0005
  batch_size: 32
  buffer_size: 5000
  batch_size_run: 8
  td_lambda: 0.0
  epsilon_start: 1.0
  epsilon_finish: 0.05
  epsilon_anneal_time: 100000
  rnn_hidden_dim: 64
  double_q: true
  obs_last_action: true
  obs_agent_id: true
  gamma: 0.99
  grad_norm_clip: 10
  target_update_interval: 200
  t_max: 10050000
  test_nepisode: 20
  test_interval: 2000
