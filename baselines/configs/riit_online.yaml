# RIIT without the off-policy stage (algorithms.md §5.10, §7.2)
base: riit
description: RIIT online variant (no off-policy stage, uniform 32 of 128, target copy after every training call)
params:
  riit_online: true
  target_update_interval: 1
