# LICA, the paper's general settings (algorithms.md §5.8, §7.2)
algo: lica
description: LICA (Adam actor 2.5e-3 / critic 5e-4; uniform 32 of 128; TD(lambda 0.6); critic target every 200 critic updates; adaptive entropy 0.06)
params:
  lr: 0.0025
  critic_lr: 0.0005
  optimizer: adam
  batch_size_run: 8
  buffer_size: 128
  batch_size: 32
  td_lambda: 0.6
  entropy_coef: 0.06
  lica_mixing_embed_dim: 64
  hypernet_embed_dim: 64
  rnn_hidden_dim: 64
  gamma: 0.99
  grad_norm_clip: 10
  target_update_interval: 200
  obs_last_action: true
  obs_agent_id: true
  t_max: 10050000
  test_nepisode: 20
  test_interval: 2000
