"""``MASACPolicy``: ``GraphPolicy`` with its two graphs replaced by MLPs on concatenations (no graph).

Agent i's state is ``s_i = MLP([o_i, o_{i+1}, ..., o_{i-1}])`` (its own observation first, the others in
cyclic order) and its global critic is ``Q_g(s_i, [a_i, a_{i+1}, ..., a_{i-1}])``: the input sizes are
``N * D`` and ``H + N * A``, so the networks are tied to N, which is what the ablation measures against
eqs. 8 / Algorithm 1. Actor, local critic, targets and the update (eqs. 9-16) are MAGAC's.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.type_aliases import Schedule
from torch import nn

from ..common.graph import critic_inputs, mlp, orthogonal_init
from ..magac.policies import GraphPolicy


def own_first(x: th.Tensor) -> th.Tensor:
    """``(B, N, F) -> (B, N, N * F)``: row i is ``[x_i, x_{i+1}, ..., x_{i-1}]``."""
    n = x.shape[1]
    return th.stack([x.roll(-i, dims=1).flatten(1) for i in range(n)], dim=1)


class ConcatObservations(nn.Module):
    """``[o_i, o_others]`` as they are, ``(B, N, D) -> (B, N, N * D)``: ``ConcatEncoder``'s input, and
    what MASAC's critics with ``critic_encoder=False`` read (every observation and action in their first
    layer)."""

    def __init__(self, obs_dim: int, n_agents: int) -> None:
        super().__init__()
        self.n_agents, self.features_dim = n_agents, n_agents * obs_dim

    def forward(self, obs: th.Tensor, class_index: Sequence[th.Tensor] | None = None) -> th.Tensor:
        if obs.shape[1] != self.n_agents:
            raise ValueError(f"MASAC was built for {self.n_agents} agents, got {obs.shape[1]}")
        return own_first(obs)


class ConcatEncoder(nn.Module):
    """``s_i = MLP([o_i, o_others])``: two layers of ``hidden_dim`` on the ``N * D`` concatenation."""

    def __init__(self, obs_dim: int, n_agents: int, hidden_dim: int, activation_fn: type[nn.Module]) -> None:
        super().__init__()
        self.concat, self.features_dim = ConcatObservations(obs_dim, n_agents), hidden_dim
        self.net = nn.Sequential(mlp(n_agents * obs_dim, [hidden_dim], hidden_dim, activation_fn), activation_fn())
        orthogonal_init(self)

    def forward(self, obs: th.Tensor, class_index: Sequence[th.Tensor] | None = None) -> th.Tensor:
        return self.net(self.concat(obs))


class ConcatCritic(nn.Module):
    """Twin ``Q_g(s_i, [a_i, a_others])`` on the ``H + N * A`` concatenation: ``-> (n_critics, B, N)``."""

    def __init__(self, features_dim: int, action_dim: int, n_agents: int, net_arch: Sequence[int],
                 activation_fn: type[nn.Module], n_critics: int) -> None:
        super().__init__()
        self.q_nets = nn.ModuleList(mlp(features_dim + n_agents * action_dim, net_arch, 1, activation_fn)
                                    for _ in range(n_critics))

    def forward(self, s: th.Tensor, a: th.Tensor, detach_others: bool = False,
                neighbors: th.Tensor | None = None) -> th.Tensor:
        """With ``detach_others`` row i reads the others' actions detached (gradient to ``a_i`` only).
        ``neighbors`` is always ``None`` here: ``MASACPolicy`` has no graph (``critic_graph_neighbors`` refused)."""
        assert neighbors is None, "MASAC's concatenation critic has no graph to restrict"
        others = own_first(a.detach() if detach_others else a)[..., a.shape[-1]:]  # [a_{i+1}, ..., a_{i-1}]
        xs = critic_inputs(s, a, others, n=len(self.q_nets))
        return th.stack([q(x).squeeze(-1) for q, x in zip(self.q_nets, xs)])


class MASACPolicy(GraphPolicy):
    """MAGAC's policy without graphs (see the module docstring). ``n_agents`` is filled in from the env.

    :param n_agents: N, fixed at construction (the concatenations are sized by it).
    """

    def __init__(self, observation_space: spaces.Box, action_space: spaces.Box, lr_schedule: Schedule,
                 n_agents: int = 1, **kwargs: Any) -> None:
        self.n_agents_fixed = int(n_agents)
        for key in ("graph_neighbors", "critic_graph_neighbors"):
            if kwargs.get(key) is not None:
                raise ValueError(f"{key}={kwargs[key]!r}: MASAC has no graph to restrict (its networks read "
                                 "every agent's observation, concatenated); drop it, or use MAGAC")
        kwargs.setdefault("n_graph_layers", 0)
        super().__init__(observation_space, action_space, lr_schedule, **kwargs)

    def make_encoder(self) -> nn.Module:
        obs_dim = int(np.prod(self.observation_space.shape))
        return ConcatEncoder(obs_dim, self.n_agents_fixed, self.hidden_dim, self.activation_fn)

    def make_raw_observations(self) -> nn.Module:
        return ConcatObservations(int(np.prod(self.observation_space.shape)), self.n_agents_fixed)

    def make_global_critic(self, features_dim: int, action_dim: int) -> nn.Module:
        return ConcatCritic(features_dim, action_dim, self.n_agents_fixed, self.net_arch, self.activation_fn,
                            self.n_critics)

    @property
    def per_agent_features(self) -> bool:
        """Never: agent i's features read every agent's observation (the concatenation)."""
        return False

    def set_agent_layout(self, agent_classes: Sequence[int]) -> None:
        if len(agent_classes) not in (1, self.n_agents_fixed):  # 1: GraphPolicy's placeholder before the env
            raise ValueError(f"MASAC's networks are sized for {self.n_agents_fixed} agents (concatenated "
                             f"inputs), the env has {len(agent_classes)}; train a model at that N")
        super().set_agent_layout(agent_classes)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), "n_agents": self.n_agents_fixed}
