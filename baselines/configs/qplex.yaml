# QPLEX with the general settings of Hu et al. (algorithms.md §7.1, preset `qplex`)
algo: qplex
description: QPLEX (Adam 1e-3, batch 128 / buffer 5000, TD(lambda 0.6), 4 kernels, 2-layer advantage hypernetworks of 64)
params:
  optimizer: adam
  lr: 0.001
  weight_decay: 0.0
  batch_size: 128
  buffer_size: 5000
  batch_size_run: 8
  td_lambda: 0.6
  epsilon_start: 1.0
  epsilon_finish: 0.05
  epsilon_anneal_time: 100000
  rnn_hidden_dim: 64
  use_per: false
  double_q: true
  obs_last_action: true
  obs_agent_id: true
  gamma: 0.99
  grad_norm_clip: 10
  target_update_interval: 200
  t_max: 10050000
  test_greedy: true
  test_nepisode: 20
  test_interval: 2000
  hypernet_embed: 64
  num_kernel: 4
  adv_hypernet_layers: 2
  adv_hypernet_embed: 64
  is_minus_one: true
  weighted_head: true
  is_adv_attention: true
  is_stop_gradient: true
