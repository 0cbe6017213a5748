"""MASAC: the "no graph" ablation of MAGAC (issue 5): the same SAC update on ``MASACPolicy``."""

from __future__ import annotations

from typing import Any, ClassVar

import torch as th
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv

from ..common.off_policy import AgentLayout
from ..magac.magac import MAGAC
from .policies import MASACPolicy


class MASAC(MAGAC):
    """MAGAC (eqs. 9-16, ``dual_critic`` included) with the graph state encoder and the global critic's
    action graph replaced by MLPs on concatenated observations / actions (``MASACPolicy``).

    Every argument is MAGAC's; the networks are sized for the env's N, so a model cannot move to another N.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": MASACPolicy, "MASACPolicy": MASACPolicy}

    def __init__(self, policy: str | type[MASACPolicy], env: GymEnv | None, policy_kwargs: dict[str, Any] | None = None,
                 device: th.device | str = "auto", **kwargs: Any) -> None:
        policy_kwargs = dict(policy_kwargs or {})
        if env is not None:
            policy_kwargs.setdefault("n_agents", AgentLayout.of(env).num_agents)
        super().__init__(policy, env, policy_kwargs=policy_kwargs, device=device, **kwargs)
