"""``MAACPolicy``: MAAC's shared squashed-Gaussian actor and its attention critic (Iqbal & Sha 2019, section 4).

Shapes are joint, ``(B, N, ...)``: B samples (env copies) of N agents. No weight depends on N: agents of
one class share the actor, the encoders, the attention and the critic head, so a model trained with 3
agents runs with 10 when the class observation sizes match. The attention is O(N^2) per sample (one
``(N, N)`` score matrix per head, built with batched matmuls).
"""

from __future__ import annotations

import contextlib
import copy
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule
from torch import nn

from ..common.graph import mlp
from ..common.sac import AgentLayoutMixin, frozen
from ..magac.policies import GraphActor

LOG_STD_MIN, LOG_STD_MAX = -20.0, 2.0
ClassIndex = Sequence[th.Tensor] | None


class ClassEncoder(nn.Module):
    """One Linear + activation per agent class c on ``[o_i[:d_c], extra_i]``: ``(B, N, D) -> (B, N, H)``.

    MAAC's per-agent embedding functions (``g_i`` for ``(o_i, a_i)``, the observation encoder for
    ``o_i``), shared by the agents of a class.

    :param class_obs_dims: unpadded observation size of each class.
    :param extra_dim: size of the per-agent input appended to the observation (the action for ``g_i``; 0: none).
    """

    def __init__(self, class_obs_dims: Sequence[int], extra_dim: int, hidden_dim: int,
                 activation_fn: type[nn.Module]) -> None:
        super().__init__()
        self.class_obs_dims, self.extra_dim, self.hidden_dim = list(class_obs_dims), extra_dim, hidden_dim
        self.encoders = nn.ModuleList(mlp(d + extra_dim, [hidden_dim], None, activation_fn)
                                      for d in self.class_obs_dims)

    def _input(self, obs: th.Tensor, extra: th.Tensor | None, c: int) -> th.Tensor:
        x = obs[..., : self.class_obs_dims[c]]
        return x if extra is None else th.cat([x, extra], dim=-1)

    def forward(self, obs: th.Tensor, extra: th.Tensor | None = None, class_index: ClassIndex = None) -> th.Tensor:
        """``class_index[c]`` lists the agents of class c (needed only with several classes)."""
        if (extra is None) != (self.extra_dim == 0):
            raise ValueError(f"this encoder takes an extra input of size {self.extra_dim}")
        if len(self.encoders) == 1:
            return self.encoders[0](self._input(obs, extra, 0))
        assert class_index is not None, "several agent classes: pass the agents of each class"
        h = obs.new_zeros(*obs.shape[:2], self.hidden_dim)
        for c, idx in enumerate(class_index):
            if len(idx):
                h[:, idx] = self.encoders[c](self._input(obs[:, idx], None if extra is None else extra[:, idx], c))
        return h


class MAACActor(GraphActor):
    """The shared policy ``pi(a_i | o_i)``: class encoder, then MAGAC's squashed-Gaussian head (SB3's
    distribution) on the encoding. MAAC's policies see only their own observation (decentralized execution).
    """

    def __init__(self, class_obs_dims: Sequence[int], action_dim: int, hidden_dim: int, net_arch: Sequence[int],
                 activation_fn: type[nn.Module]) -> None:
        super().__init__(hidden_dim, action_dim, net_arch, activation_fn)
        self.encoder = ClassEncoder(class_obs_dims, 0, hidden_dim, activation_fn)
        self.class_index: ClassIndex = None  # set by MAACPolicy.set_agent_layout

    def latent_params(self, obs: th.Tensor) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        return super().latent_params(self.encoder(obs, class_index=self.class_index))


class AttentionQ(nn.Module):
    """One attention critic (the paper's Figure 1), ``Q_i(o, a) = f(e_i, x_i)``, for every agent i at once.

    - ``e_i = g(o_i, a_i)``: the (observation, action) embedding (one layer, per class);
    - ``s_i``: the observation encoding (one layer, per class); agent i's queries are ``W_q^h s_i``, as in
      the authors' code (the paper writes ``W_q e_i``): what agent i attends to does not depend on its own
      action, so the actor's gradient through ``Q_i`` reaches ``a_i`` through ``e_i`` only;
    - keys ``W_k^h e_j`` and values ``sigma(V^h e_j)`` of the *other* agents j != i; weights
      ``alpha_ij^h = softmax_{j != i}(q_i^h . k_j^h / sqrt(d))``; ``x_i = [sum_j alpha_ij^h v_j^h]_h``;
    - ``f``: an MLP head on ``[e_i, x_i]`` (eq. 2 of the paper). The authors' code feeds ``[s_i, x_i]`` and
      outputs one value per discrete action; with continuous actions ``a_i`` must be an input, hence ``e_i``.

    The heads' ``W_q^h, W_k^h, V^h`` are shared by all agents (and classes); the heads are stacked in one
    Linear each (head h owns rows ``h*d:(h+1)*d``), ``d = hidden_dim // n_heads``.
    """

    def __init__(self, class_obs_dims: Sequence[int], action_dim: int, hidden_dim: int, n_heads: int,
                 net_arch: Sequence[int], activation_fn: type[nn.Module]) -> None:
        super().__init__()
        if n_heads < 1 or hidden_dim % n_heads:
            raise ValueError(f"hidden_dim {hidden_dim} is not a multiple of n_heads {n_heads}")
        self.n_heads, self.head_dim = n_heads, hidden_dim // n_heads
        self.sa_encoder = ClassEncoder(class_obs_dims, action_dim, hidden_dim, activation_fn)  # g: e_i
        self.s_encoder = ClassEncoder(class_obs_dims, 0, hidden_dim, activation_fn)  # s_i
        self.query = nn.Linear(hidden_dim, hidden_dim, bias=False)
        self.key = nn.Linear(hidden_dim, hidden_dim, bias=False)
        self.value = nn.Sequential(nn.Linear(hidden_dim, hidden_dim), activation_fn())
        self.head = mlp(2 * hidden_dim, net_arch, 1, activation_fn)

    def _heads(self, x: th.Tensor) -> th.Tensor:
        """``(B, N, n_heads * d) -> (n_heads, B, N, d)``."""
        b, n, _ = x.shape
        return x.reshape(b, n, self.n_heads, self.head_dim).permute(2, 0, 1, 3)

    def attend(self, obs: th.Tensor, actions: th.Tensor, detach_others: bool = False,
               class_index: ClassIndex = None) -> tuple[th.Tensor, th.Tensor, th.Tensor, th.Tensor]:
        """``e (B, N, H)``, ``x (B, N, H)``, weights ``(n_heads, B, N, N)`` (zero on the diagonal) and the
        raw scores ``(n_heads, B, N, N)`` (zero on the diagonal).

        With ``detach_others`` the keys and values read ``e.detach()``: ``Q_i`` then moves with ``a_i`` only
        (the actor's loss: agent i's policy gradient, not the other agents', through ``Q_i``).
        """
        e = self.sa_encoder(obs, actions, class_index)
        e_others = e.detach() if detach_others else e
        b, n, _ = e.shape
        if n == 1:  # nobody to attend to
            zeros = e.new_zeros(self.n_heads, b, 1, 1)
            return e, th.zeros_like(e), zeros, zeros
        q = self._heads(self.query(self.s_encoder(obs, class_index=class_index)))  # (h, B, N, d)
        k = self._heads(self.key(e_others))
        v = self._heads(self.value(e_others))
        scores = q @ k.transpose(-1, -2) / math.sqrt(self.head_dim)  # (h, B, N, N): row i = agent i's query
        self_mask = th.eye(n, dtype=th.bool, device=e.device)
        weights = th.softmax(scores.masked_fill(self_mask, float("-inf")), dim=-1)  # exactly 0 on j == i
        x = (weights @ v).permute(1, 2, 0, 3).reshape(b, n, -1)  # (B, N, n_heads * d)
        return e, x, weights, scores.masked_fill(self_mask, 0.0)

    def forward(self, obs: th.Tensor, actions: th.Tensor, detach_others: bool = False,
                class_index: ClassIndex = None) -> tuple[th.Tensor, th.Tensor]:
        """``Q (B, N)`` and the mean squared attention score over the pairs j != i (the authors' regularizer)."""
        e, x, _, scores = self.attend(obs, actions, detach_others, class_index)
        n = obs.shape[1]
        penalty = scores.pow(2).sum() / max(scores.numel() * (n - 1) / n, 1)
        return self.head(th.cat([e, x], dim=-1)).squeeze(-1), penalty


class AttentionCritic(nn.Module):
    """``n_critics`` independent attention critics (twin by default, SAC's clipped double Q): ``-> (K, B, N)``."""

    def __init__(self, class_obs_dims: Sequence[int], action_dim: int, hidden_dim: int, n_heads: int,
                 net_arch: Sequence[int], activation_fn: type[nn.Module], n_critics: int) -> None:
        super().__init__()
        self.q_nets = nn.ModuleList(AttentionQ(class_obs_dims, action_dim, hidden_dim, n_heads, net_arch,
                                               activation_fn) for _ in range(n_critics))
        self.class_index: ClassIndex = None  # set by MAACPolicy.set_agent_layout

    def evaluate(self, obs: th.Tensor, actions: th.Tensor, detach_others: bool = False
                 ) -> tuple[th.Tensor, th.Tensor]:
        """``Q (K, B, N)`` and the attention-score penalty summed over the K critics (see ``AttentionQ.attend``
        for ``detach_others``)."""
        out = [q(obs, actions, detach_others, self.class_index) for q in self.q_nets]
        return th.stack([q for q, _ in out]), sum((p for _, p in out), obs.new_zeros(()))

    def forward(self, obs: th.Tensor, actions: th.Tensor, detach_others: bool = False) -> th.Tensor:
        """``Q (K, B, N)`` for observations ``(B, N, D)`` and actions ``(B, N, A)`` in [-1, 1]."""
        return self.evaluate(obs, actions, detach_others)[0]

    def attention_weights(self, obs: th.Tensor, actions: th.Tensor, critic: int = 0) -> th.Tensor:
        """Critic ``critic``'s attention weights ``(n_heads, B, N, N)``: row i is agent i's distribution over
        the other agents (it sums to one over j != i; the diagonal is zero)."""
        if obs.dim() == 2:
            obs, actions = obs.unsqueeze(0), actions.unsqueeze(0)
        return self.q_nets[critic].attend(obs, actions, class_index=self.class_index)[2]


class MAACPolicy(AgentLayoutMixin, BasePolicy):
    """MAAC's policy: the shared actor, the attention critic (twin by default) and its target.

    Nothing here depends on N: the agent layout (``set_agent_layout``) is runtime state.

    :param class_obs_dims: unpadded observation size per agent class (filled in from the env).
    :param hidden_dim: width of the embeddings ``e_i``, ``s_i``, the attention and the actor's first layer
        (the paper: 128).
    :param n_heads: attention heads (the paper: 4); ``hidden_dim`` must be a multiple of it.
    :param net_arch: hidden sizes after the first layer, of both the actor and the critic head ``f``
        (the paper: ``[128]``, i.e. two-layer ``f`` and a three-layer policy).
    :param activation_fn: the paper's code uses leaky ReLU.
    :param n_critics: 2 (default): twin attention critics, min for the targets and the actor (SAC); 1: the
        paper's single critic.
    """

    def __init__(self, observation_space: spaces.Box, action_space: spaces.Box, lr_schedule: Schedule,
                 class_obs_dims: Sequence[int] | None = None, hidden_dim: int = 128, n_heads: int = 4,
                 net_arch: Sequence[int] = (128,), activation_fn: type[nn.Module] = nn.LeakyReLU,
                 n_critics: int = 2, optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
                 optimizer_kwargs: dict[str, Any] | None = None, use_sde: bool = False) -> None:
        super().__init__(observation_space, action_space, optimizer_class=optimizer_class,
                         optimizer_kwargs=optimizer_kwargs, squash_output=True)
        if use_sde:
            raise ValueError("MAACPolicy does not support gSDE (use_sde=True)")
        if n_critics < 1:
            raise ValueError(f"n_critics must be at least 1, got {n_critics}")
        obs_dim = int(np.prod(observation_space.shape))
        self.class_obs_dims = list(class_obs_dims or [obs_dim])
        if max(self.class_obs_dims) > obs_dim:
            raise ValueError(f"class_obs_dims {self.class_obs_dims} exceed the observation size {obs_dim}")
        self.hidden_dim, self.n_heads, self.net_arch = hidden_dim, n_heads, list(net_arch)
        self.activation_fn, self.n_critics = activation_fn, n_critics
        action_dim = int(np.prod(action_space.shape))
        self.actor = MAACActor(self.class_obs_dims, action_dim, hidden_dim, self.net_arch, activation_fn)
        self.critic = AttentionCritic(self.class_obs_dims, action_dim, hidden_dim, n_heads, self.net_arch,
                                      activation_fn, n_critics)
        self.critic_target = copy.deepcopy(self.critic).requires_grad_(False)
        self.critic_target.train(False)
        self.actor_optimizer = optimizer_class(self.actor.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs)
        self.critic_optimizer = optimizer_class(self.critic.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs)
        self.set_agent_layout([0])

    # ----- layout (runtime state, never a constructor argument) -----------------------------------
    def set_agent_layout(self, agent_classes: Sequence[int]) -> None:
        """Tell the policy the class of each of the N agents it will see (N is not a weight)."""
        super().set_agent_layout(agent_classes)
        for module in (self.actor, self.critic, self.critic_target):
            module.class_index = self.class_index

    def frozen_critic(self) -> contextlib.AbstractContextManager[None]:
        """No weight gradients for the critic inside (the actor loss needs only ``dQ/da``)."""
        return frozen([self.critic])

    # ----- SB3 policy API ------------------------------------------------------------------------
    def forward(self, obs: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        return self._predict(obs, deterministic=deterministic)

    def _predict(self, observation: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        obs = self.joint(observation)  # type: ignore[arg-type]  # (B, N, D)
        return self.actor(obs, deterministic=deterministic).reshape(-1, self.actor.mu.out_features)

    def set_training_mode(self, mode: bool) -> None:
        self.actor.train(mode)
        self.critic.train(mode)
        self.training = mode

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(class_obs_dims=self.class_obs_dims, hidden_dim=self.hidden_dim, n_heads=self.n_heads,
                    net_arch=self.net_arch, activation_fn=self.activation_fn, n_critics=self.n_critics,
                    optimizer_class=self.optimizer_class, optimizer_kwargs=self.optimizer_kwargs)
        return data
