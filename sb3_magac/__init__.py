"""sb3-magac: graph-based multi-agent soft actor-critic (MAGAC) in the shape of Stable-Baselines3."""

from .common.buffers import MultiAgentReplayBuffer
from .common.off_policy import MultiAgentOffPolicyAlgorithm
from .magac import MAGAC, GraphPolicy

__version__ = "0.1.0"
__all__ = ["MAGAC", "GraphPolicy", "MultiAgentOffPolicyAlgorithm", "MultiAgentReplayBuffer", "__version__"]
