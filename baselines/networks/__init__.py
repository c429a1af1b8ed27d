"""Torch modules only: per-agent networks and mixers (docs/reference/algorithms.md §2, §4)."""

from baselines.networks.agents import AGENTS, MLPAgent, RNNAgent, build_agent
from baselines.networks.mixers import (
    MIXERS,
    CentralQMixer,
    QattenMixer,
    QMixer,
    QMIXMixer,
    QPLEXMixer,
    VDNMixer,
    build_mixer,
    positive_map,
)

__all__ = [
    "AGENTS",
    "MIXERS",
    "CentralQMixer",
    "MLPAgent",
    "QMIXMixer",
    "QMixer",
    "QPLEXMixer",
    "QattenMixer",
    "RNNAgent",
    "VDNMixer",
    "build_agent",
    "build_mixer",
    "positive_map",
]
