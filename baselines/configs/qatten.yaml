# Qatten with the general settings of Hu et al. (algorithms.md §7.1, preset `qatten`)
algo: qatten
description: Qatten (Adam 1e-3, batch 128 / buffer 5000, TD(lambda 0.6), 4 attention heads, keys from each agent's observation)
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
  n_attention_head: 4
  n_query_embedding_layer1: 64
  n_query_embedding_layer2: 32
  n_key_embedding_layer1: 32
  n_head_embedding_layer1: 64
  n_head_embedding_layer2: 4
  n_constrant_value: 32
  type: weighted
  qatten_key_input: obs
