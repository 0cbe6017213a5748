"""What every multi-agent algorithm of sb3-magac shares: the base algorithm, the joint buffer, the graph."""

from .buffers import MultiAgentReplayBuffer, MultiAgentReplayBufferSamples
from .graph import GraphStateEncoder, ObservationEncoder, StateEncoder, aggregate_others
from .off_policy import AgentLayout, MultiAgentOffPolicyAlgorithm

__all__ = [
    "AgentLayout",
    "GraphStateEncoder",
    "MultiAgentOffPolicyAlgorithm",
    "MultiAgentReplayBuffer",
    "MultiAgentReplayBufferSamples",
    "ObservationEncoder",
    "StateEncoder",
    "aggregate_others",
]
