# per-map override documented by the reference (algorithms.md §7.1)
base: qmix_high_sample_efficiency
description: QMIX for 5m_vs_6m (high sample efficiency with lambda 0.3)
params:
  td_lambda: 0.3
