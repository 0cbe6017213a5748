from .maddpg import MADDPG
from .policies import MADDPGPolicy

__all__ = ["MADDPG", "MADDPGPolicy"]
