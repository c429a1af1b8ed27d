# RIIT, the paper's general settings (algorithms.md §5.10, §7.2)
algo: riit
description: RIIT (Adam 1e-3 actor and critic, eps 1e-7; on latest 32 of 128, off uniform 64 of 5000; lambda 0.6; adaptive entropy 0.03)
params:
  lr: 0.001
  critic_lr: 0.001
  optimizer: adam
  optimizer_kwargs:
    eps: 1.0e-07
  batch_size_run: 8
  buffer_size: 128
  batch_size: 32
  off_buffer_size: 5000
  off_batch_size: 64
  lambd: 0.6
  entropy_coef: 0.03
  critic_hidden_dim: 128
  mixing_embed_dim: 32
  hypernet_layers: 1
  monotonic: true
  rnn_hidden_dim: 64
  gamma: 0.99
  grad_norm_clip: 10
  target_update_interval: 200
  obs_last_action: true
  obs_agent_id: true
  t_max: 10050000
  test_nepisode: 20
  test_interval: 2000
