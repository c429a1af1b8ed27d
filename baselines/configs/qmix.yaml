# QMIX with the finetuned settings of Hu et al. (algorithms.md §7.1, preset `qmix`)
algo: qmix
description: finetuned QMIX (Adam 1e-3, batch 128 / buffer 5000, TD(lambda 0.6), eps anneal 100k)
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
  mixing_embed_dim: 32
  hypernet_embed: 64
  use_layer_norm: false
  use_orthogonal: false
  gain: 0.01
  use_per: false
  per_alpha: 0.6
  per_beta: 0.4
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
