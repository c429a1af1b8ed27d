# per-map setting documented by the reference (algorithms.md §7.1): qmix_large
base: qmix_large
description: QMIX for 3s5z_vs_3s6z (= qmix_large)
params: {}
