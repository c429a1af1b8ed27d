# QMIX on the largest battle map: the replay buffer is stored quantised to 8 bits so that 5000
# episodes of 27 agents x 285 observation features fit in about 7.6 GiB (float32: about 30 GiB)
base: qmix
description: QMIX for 27m_vs_30m (uint8 replay storage)
params:
  buffer_dtype: uint8
