"""MASAC: the "no graph" ablation of MAGAC (issue 5): the same SAC update on ``MASACPolicy``."""

from __future__ import annotations

from typing import ClassVar

from stable_baselines3.common.policies import BasePolicy

from ..magac.magac import MAGAC
from .policies import MASACPolicy


class MASAC(MAGAC):
    """MAGAC (eqs. 9-16, ``dual_critic`` included) with the graph state encoder and the global critic's
    action graph replaced by MLPs on concatenated observations / actions (``MASACPolicy``).

    Every argument is MAGAC's; the networks are sized for the env's N, so a model cannot move to another N.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": MASACPolicy, "MASACPolicy": MASACPolicy}
    sized_for_n = True
