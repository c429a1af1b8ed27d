# CW-QMIX (central weighting) with QMIX's settings (algorithms.md §7.1, preset `cw_qmix`)
algo: cw_qmix
description: CW-QMIX (central weighting); QMixer E 32 / Hh 64 (2 layers), central GRU 64 and central mixer 256, w 0.1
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
  mixing_embed_dim: 32
  hypernet_embed: 64
  hypernet_layers: 2
  central_mixer: ff
  central_rnn_hidden_dim: 64
  central_mixing_embed_dim: 256
  central_action_embed: 1
  w: 0.1
  hysteretic_qmix: false
  central_loss: 1
  qmix_loss: 1
