"""sb3-magac: graph-based multi-agent soft actor-critic (MAGAC) in the shape of Stable-Baselines3."""

from .common.buffers import MultiAgentReplayBuffer
from .common.evaluation import episode_scores
from .common.inputs import RewardConfigWarning
from .common.off_policy import MultiAgentOffPolicyAlgorithm
from .maac import MAAC, MAACPolicy
from .maddpg import MADDPG, MADDPGPolicy
from .magac import MAGAC, GraphPolicy
from .masac import MASAC, MASACPolicy

__version__ = "0.1.0"
__all__ = ["MAAC", "MADDPG", "MAGAC", "MASAC", "GraphPolicy", "MAACPolicy", "MADDPGPolicy", "MASACPolicy",
           "MultiAgentOffPolicyAlgorithm", "MultiAgentReplayBuffer", "RewardConfigWarning", "__version__",
           "episode_scores"]
