# RIIT without the off-policy stage (algorithms.md §5.10, §7.2)
base: riit
description: RIIT online variant (no off-policy stage, uniform 32 of 128, target copy after every training call)
params:
  riit_online: true
  off_buffer_size: 0  # no off-policy ring (riit's 5000 would go unread)
  target_update_interval: 1
