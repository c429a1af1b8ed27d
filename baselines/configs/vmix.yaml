# VMIX, the paper's general settings (algorithms.md §5.7, §7.2)
algo: vmix
description: VMIX (one RMSprop 1e-3; the 8 newest episodes; TD(lambda 0.8) on V_tot; eps-mixed 0.5 -> 0 over 100k; ent 0.01, vf 0.1)
params:
  lr: 0.001
  optimizer: rmsprop
  batch_size_run: 8
  buffer_size: 8
  batch_size: 8
  td_lambda: 0.8
  vf_coef: 0.1
  ent_coef: 0.01
  epsilon_start: 0.5
  epsilon_finish: 0.0
  epsilon_anneal_time: 100000
  mixing_embed_dim: 32
  hypernet_embed: 64
  hypernet_layers: 2
  monotonic: true
  rnn_hidden_dim: 64
  gamma: 0.99
  grad_norm_clip: 10
  obs_last_action: true
  obs_agent_id: true
  t_max: 10050000
  test_nepisode: 20
  test_interval: 2000
