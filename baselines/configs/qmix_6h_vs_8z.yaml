# per-map override documented by the reference (algorithms.md §7.1)
base: qmix
description: QMIX for 6h_vs_8z (lambda 0.3, eps anneal 500k)
params:
  td_lambda: 0.3
  epsilon_anneal_time: 500000
