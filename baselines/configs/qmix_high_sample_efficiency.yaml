# QMIX with fewer parallel episodes and a smaller buffer (algorithms.md §7.1)
base: qmix
description: QMIX high sample efficiency (4 envs, batch 64 / buffer 2500, lambda 0.5)
params:
  batch_size: 64
  buffer_size: 2500
  batch_size_run: 4
  td_lambda: 0.5
