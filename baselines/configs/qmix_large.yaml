# QMIX with a larger agent and mixer, the finetuned setting for 3s5z_vs_3s6z (algorithms.md §7.1)
base: qmix
description: QMIX large (GRU 256, mixer E 64 / Hh 256)
params:
  rnn_hidden_dim: 256
  mixing_embed_dim: 64
  hypernet_embed: 256
