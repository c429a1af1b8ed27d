# DOP, the paper's settings (algorithms.md §5.9, §7.2, §11.3, §11.9)
algo: dop
description: DOP (RMSprop 5e-4, critic_lr 5e-4; critic on uniform 32 of 64 + off uniform 64 of 5000; actor latest 32; TD(0.8), TB(0.93, 5); eps 0.5 -> 0.05 over 500k)
params:
  lr: 0.0005
  critic_lr: 0.0005
  optimizer: rmsprop
  batch_size_run: 8
  buffer_size: 64
  batch_size: 32
  off_buffer_size: 5000
  off_batch_size: 64
  td_lambda: 0.8
  tb_lambda: 0.93
  tb_step: 5
  entropy_coef: 0.0
  critic_hidden_dim: 256
  mixing_embed_dim: 32
  epsilon_start: 0.5
  epsilon_finish: 0.05
  epsilon_anneal_time: 500000
  rnn_hidden_dim: 64
  gamma: 0.99
  grad_norm_clip: 20
  target_update_interval: 600
  obs_last_action: true
  obs_agent_id: true
  t_max: 10050000
  test_nepisode: 20
  test_interval: 2000
