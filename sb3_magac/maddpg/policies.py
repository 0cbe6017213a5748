"""``MADDPGPolicy``: MADDPG's deterministic actors and centralized critics (Lowe et al. 2017), with targets.

The N agents' networks are stacked: an ``AgentLinear`` layer holds N weight matrices and applies agent
i's matrix to agent i's row, so N separate MLPs cost one batched matmul per layer instead of N module
calls. With ``share_parameters=True`` every layer holds a single matrix that all agents use.
"""

from __future__ import annotations

import contextlib
import copy
import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule
from torch import nn

from ..common.sac import frozen


class AgentLinear(nn.Module):
    """``n_nets`` linear layers applied agent-wise: ``(..., N, in) -> (..., N, out)``.

    ``n_nets`` is N (agent i's row goes through matrix i) or 1 (one matrix shared by all agents).
    ``weight`` is ``(n_nets, in_features, out_features)``; initialized as ``nn.Linear`` is (uniform in
    ``+-1/sqrt(in_features)``, weights and biases).
    """

    def __init__(self, n_nets: int, in_features: int, out_features: int) -> None:
        super().__init__()
        self.n_nets, self.in_features, self.out_features = n_nets, in_features, out_features
        bound = 1.0 / math.sqrt(in_features)
        self.weight = nn.Parameter(th.empty(n_nets, in_features, out_features).uniform_(-bound, bound))
        self.bias = nn.Parameter(th.empty(n_nets, 1, out_features).uniform_(-bound, bound))

    def forward(self, x: th.Tensor) -> th.Tensor:
        lead = x.shape[:-1]
        if self.n_nets == 1:  # shared: every row through the same matrix
            return th.addmm(self.bias[0], x.reshape(-1, self.in_features), self.weight[0]).reshape(
                *lead, self.out_features)
        if x.shape[-2] != self.n_nets:
            raise ValueError(f"{x.shape[-2]} agents but this layer holds networks for {self.n_nets}")
        xt = x.reshape(-1, self.n_nets, self.in_features).transpose(0, 1)  # (N, B, in)
        out = th.baddbmm(self.bias, xt, self.weight)  # (N, B, out): agent i's rows @ matrix i
        return out.transpose(0, 1).reshape(*lead, self.out_features)

    def extra_repr(self) -> str:
        return f"n_nets={self.n_nets}, in_features={self.in_features}, out_features={self.out_features}"


def agent_mlp(n_nets: int, in_dim: int, hidden: Sequence[int], out_dim: int,
              activation_fn: type[nn.Module]) -> nn.Sequential:
    """``n_nets`` stacked MLPs: ``AgentLinear`` + activation per hidden size, then a linear output layer."""
    layers: list[nn.Module] = []
    for h in hidden:
        layers += [AgentLinear(n_nets, in_dim, h), activation_fn()]
        in_dim = h
    layers.append(AgentLinear(n_nets, in_dim, out_dim))
    return nn.Sequential(*layers)


def clip_grad_norm_per_net(params: Iterable[nn.Parameter], max_norm: float) -> None:
    """Clip the gradient norm of each stacked network separately (the original MADDPG clips per agent).

    Every parameter has the network index as its first dimension (``AgentLinear``).
    """
    grads = [p.grad for p in params if p.grad is not None]
    if not grads:
        return
    norms = th.stack([g.pow(2).flatten(1).sum(1) for g in grads]).sum(0).sqrt()  # (n_nets,)
    scale = (max_norm / (norms + 1e-6)).clamp(max=1.0)
    for g in grads:
        g.mul_(scale.view(-1, *([1] * (g.dim() - 1))))


class MADDPGActor(nn.Module):
    """Deterministic actors ``mu_i(o_i)`` with a tanh output in [-1, 1]: ``(B, N, D) -> (B, N, A)``."""

    def __init__(self, n_nets: int, obs_dim: int, action_dim: int, net_arch: Sequence[int],
                 activation_fn: type[nn.Module]) -> None:
        super().__init__()
        self.mu = agent_mlp(n_nets, obs_dim, net_arch, action_dim, activation_fn)

    def forward(self, obs: th.Tensor) -> th.Tensor:
        return th.tanh(self.mu(obs))


class CentralizedCritic(nn.Module):
    """One critic per agent on every agent's observation and action: ``Q_i(o_1..o_N, a_1..a_N)``.

    Its input has ``N * (obs_dim + action_dim)`` entries: it grows with N (what the paper's comparison is
    about). Agent i's critic reads the agents in the order i, i+1, ..., i-1 (observations, then actions):
    a fixed permutation per critic, which changes nothing for separate critics and tells a shared critic
    whose value it estimates. ``-> (B, N)``.
    """

    def __init__(self, n_nets: int, n_agents: int, obs_dim: int, action_dim: int, net_arch: Sequence[int],
                 activation_fn: type[nn.Module]) -> None:
        super().__init__()
        self.n_agents = n_agents
        self.q_net = agent_mlp(n_nets, n_agents * (obs_dim + action_dim), net_arch, 1, activation_fn)
        ego = (np.arange(n_agents)[:, None] + np.arange(n_agents)[None, :]) % n_agents  # ego[i, k] = (i + k) % N
        self.register_buffer("ego", th.as_tensor(ego, dtype=th.long), persistent=False)

    def forward(self, obs: th.Tensor, actions: th.Tensor, own_actions: th.Tensor | None = None) -> th.Tensor:
        """``Q_i`` for every agent i; ``own_actions`` (B, N, A), if given, replaces agent i's own action in
        critic i's input only (the actor update: ``a_i = mu_i(o_i)``, the others' actions as sampled)."""
        if obs.shape[1] != self.n_agents:
            raise ValueError(f"the centralized critic was built for {self.n_agents} agents, got {obs.shape[1]}")
        o = obs[:, self.ego].flatten(2)  # (B, N, N*D): row i = o_i, o_{i+1}, ..., o_{i-1}
        a = actions[:, self.ego]  # (B, N, N, A)
        if own_actions is not None:
            a = th.cat([own_actions.unsqueeze(2), a[:, :, 1:]], dim=2)  # position 0 of row i is agent i
        return self.q_net(th.cat([o, a.flatten(2)], dim=-1)).squeeze(-1)  # (B, N)


class MADDPGPolicy(BasePolicy):
    """MADDPG's actors, centralized critics and their target copies, for N agents.

    :param n_agents: N, the agents the critics (and, unless shared, the actors) are built for.
    :param class_obs_dims: unpadded observation size of each agent class (from the VecEnv). Networks read
        the padded observation; ``share_parameters=True`` needs a single class.
    :param share_parameters: one actor and one critic for all agents instead of one per agent.
    :param net_arch: hidden sizes of the actor and of the critic.
    """

    def __init__(self, observation_space: spaces.Box, action_space: spaces.Box, lr_schedule: Schedule,
                 n_agents: int = 1, class_obs_dims: Sequence[int] | None = None, share_parameters: bool = False,
                 net_arch: Sequence[int] = (128, 128), activation_fn: type[nn.Module] = nn.ReLU,
                 optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
                 optimizer_kwargs: dict[str, Any] | None = None, use_sde: bool = False) -> None:
        super().__init__(observation_space, action_space, optimizer_class=optimizer_class,
                         optimizer_kwargs=optimizer_kwargs, squash_output=True)
        if use_sde:
            raise ValueError("MADDPGPolicy does not support gSDE (use_sde=True)")
        obs_dim, action_dim = int(np.prod(observation_space.shape)), int(np.prod(action_space.shape))
        self.class_obs_dims = list(class_obs_dims or [obs_dim])
        if share_parameters and len(self.class_obs_dims) > 1:
            raise ValueError(f"share_parameters=True needs agents of one class; these have "
                             f"{len(self.class_obs_dims)} (class_obs_dims={self.class_obs_dims})")
        self.n_agents, self.share_parameters = int(n_agents), bool(share_parameters)
        self.net_arch, self.activation_fn = list(net_arch), activation_fn
        n_nets = 1 if share_parameters else self.n_agents
        self.actor = MADDPGActor(n_nets, obs_dim, action_dim, self.net_arch, activation_fn)
        self.critic = CentralizedCritic(n_nets, self.n_agents, obs_dim, action_dim, self.net_arch, activation_fn)
        self.actor_target = copy.deepcopy(self.actor).requires_grad_(False)
        self.critic_target = copy.deepcopy(self.critic).requires_grad_(False)
        self.actor_optimizer = optimizer_class(self.actor.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs)
        self.critic_optimizer = optimizer_class(self.critic.parameters(), lr=lr_schedule(1),
                                                **self.optimizer_kwargs)
        self.set_agent_layout([0] * self.n_agents)

    # ----- layout ---------------------------------------------------------------------------------
    def set_agent_layout(self, agent_classes: Sequence[int]) -> None:
        """The class of each agent ``predict`` will see; separate actors act only for the N they were built for."""
        agent_classes = [int(c) for c in agent_classes]
        if not self.share_parameters and len(agent_classes) != self.n_agents:
            raise ValueError(f"this MADDPG policy has separate networks for {self.n_agents} agents and cannot "
                             f"act for {len(agent_classes)}")
        self.agent_classes = agent_classes

    def joint(self, obs: th.Tensor) -> th.Tensor:
        """Group flat slots ``(B * N, D)`` into joint samples ``(B, N, D)``."""
        if obs.dim() == 3:
            return obs
        n = len(self.agent_classes)
        if obs.shape[0] % n:
            raise ValueError(f"{obs.shape[0]} observations are not a whole number of groups of {n} agents: "
                             "the policy acts on every agent's observation at once; pass (N, D) for one env copy "
                             "or (n_envs * N, D), slots env-major")
        return obs.reshape(-1, n, obs.shape[-1])

    def frozen_critic(self) -> contextlib.AbstractContextManager[None]:
        """No weight gradients for the critic inside (the actor loss needs only ``dQ/da``)."""
        return frozen([self.critic])

    # ----- SB3 policy API ------------------------------------------------------------------------
    def forward(self, obs: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        return self._predict(obs, deterministic=deterministic)

    def _predict(self, observation: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        """Deterministic either way: exploration noise is added by ``MADDPG._sample_action``."""
        actions = self.actor(self.joint(observation))  # (B, N, A)
        return actions.reshape(-1, actions.shape[-1])

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(n_agents=self.n_agents, class_obs_dims=self.class_obs_dims,
                    share_parameters=self.share_parameters, net_arch=self.net_arch,
                    activation_fn=self.activation_fn, optimizer_class=self.optimizer_class,
                    optimizer_kwargs=self.optimizer_kwargs)
        return data
