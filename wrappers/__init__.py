"""The environment side of sb3-magac: PettingZoo/mpe2 ParallelEnvs as one SB3 ``VecEnv``.

``from sb3_magac.wrappers import make_vec_env`` is the entry point; see ``scenarios.py`` for the env ids.
This package never imports the algorithms.
"""

from .scenarios import RewardSplit, Split, make_parallel_env, make_vec_env, mpe2_module, parse_env_id, valid_kwargs
from .scripted import FleePolicy, RandomPolicy, ScriptedAgents, ScriptedPolicy
from .vec_env import MultiAgentVecEnv, agent_class_name

__all__ = [
    "FleePolicy",
    "MultiAgentVecEnv",
    "RandomPolicy",
    "RewardSplit",
    "ScriptedAgents",
    "ScriptedPolicy",
    "Split",
    "agent_class_name",
    "make_parallel_env",
    "make_vec_env",
    "mpe2_module",
    "parse_env_id",
    "valid_kwargs",
]
