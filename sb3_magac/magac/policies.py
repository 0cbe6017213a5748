"""``GraphPolicy``: MAGAC's actor, local critic and global critic on one graph state encoder (Figure 2)."""

from __future__ import annotations

import contextlib
import copy
from collections.abc import Sequence
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.distributions import SquashedDiagGaussianDistribution
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule
from torch import nn

from ..common.graph import (
    AGGREGATIONS,
    GraphLayer,
    PerCriticEncoder,
    RawObservations,
    StateEncoder,
    check_graph_neighbors,
    critic_inputs,
    mlp,
    observed_neighbors,
)
from ..common.sac import AgentLayoutMixin, frozen

LOG_STD_MIN, LOG_STD_MAX = -20.0, 2.0
ENCODER_MODES = ("critic", "actor", "separate")


class GraphActor(nn.Module):
    """SAC actor on ``s_i``: a squashed Gaussian ``pi(a_i | s_i)`` (SB3's distribution)."""

    def __init__(self, features_dim: int, action_dim: int, net_arch: Sequence[int],
                 activation_fn: type[nn.Module]) -> None:
        super().__init__()
        self.latent = mlp(features_dim, net_arch, None, activation_fn)
        last = net_arch[-1] if net_arch else features_dim
        self.mu = nn.Linear(last, action_dim)
        self.log_std = nn.Linear(last, action_dim)
        self.dist = SquashedDiagGaussianDistribution(action_dim)

    def _params(self, s: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        return self.latent_params(s)[1:]

    def latent_params(self, s: th.Tensor) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        """The last hidden layer ``z`` and the Gaussian's mean and log std read from it, one row per agent."""
        z = self.latent(s.reshape(-1, s.shape[-1]))  # agents as batch rows: SB3's distribution sums dim 1
        return z, self.mu(z), th.clamp(self.log_std(z), LOG_STD_MIN, LOG_STD_MAX)

    def forward(self, s: th.Tensor, deterministic: bool = False) -> th.Tensor:
        """Actions ``(B, N, A)`` for states ``(B, N, H)``."""
        mean, log_std = self._params(s)
        return self.dist.actions_from_params(mean, log_std, deterministic=deterministic).reshape(
            *s.shape[:-1], -1)

    def action_log_prob(self, s: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """Reparameterized ``a ~ pi(.|s)`` and ``log pi(a|s)``: ``(B, N, H) -> (B, N, A), (B, N)``."""
        mean, log_std = self._params(s)
        actions, log_prob = self.dist.log_prob_from_params(mean, log_std)
        return actions.reshape(*s.shape[:-1], -1), log_prob.reshape(s.shape[:-1])


class LocalCritic(nn.Module):
    """Twin local critics ``Q_i(s_i, a_i)`` on individual rewards (eq. 13): ``-> (n_critics, B, N)``.

    :param first_layers: with ``share_critic_layer``, the global critics' embeddings of ``[s_j, a_j]``
        (``GlobalCritic.first_layers``): local critic k reads global critic k's, then its own layers.
    """

    def __init__(self, features_dim: int, action_dim: int, net_arch: Sequence[int],
                 activation_fn: type[nn.Module], n_critics: int,
                 first_layers: Sequence[nn.Module] | None = None) -> None:
        super().__init__()
        if first_layers is None:
            self.q_nets = nn.ModuleList(mlp(features_dim + action_dim, net_arch, 1, activation_fn)
                                        for _ in range(n_critics))
        else:
            self.q_nets = nn.ModuleList(nn.Sequential(first, mlp(net_arch[0], net_arch[1:], 1, activation_fn))
                                        for first in first_layers)

    def forward(self, s: th.Tensor, a: th.Tensor) -> th.Tensor:
        xs = critic_inputs(s, a, n=len(self.q_nets))
        return th.stack([q(x).squeeze(-1) for q, x in zip(self.q_nets, xs)])


class GlobalCritic(nn.Module):
    """Twin global critics ``Q_g(s_i, a)`` on the team reward (eq. 15).

    The other agents' actions reach agent i through the graph: node j carries ``[s_j, a_j]``, embedded,
    then ``n_layers`` graph layers (mean over the others, concat with self), then an MLP head. The
    input size never grows with N. ``-> (n_critics, B, N)``.
    """

    def __init__(self, features_dim: int, action_dim: int, net_arch: Sequence[int],
                 activation_fn: type[nn.Module], n_critics: int, n_layers: int, aggregation: str,
                 attention_heads: int = 4) -> None:
        super().__init__()
        width = net_arch[0] if net_arch else features_dim
        self.nets = nn.ModuleList(
            nn.ModuleDict({
                "embed": mlp(features_dim + action_dim, [width], None, activation_fn),
                "graph": nn.ModuleList(GraphLayer(width, width, activation_fn, aggregation,
                                                  attention_heads=attention_heads)
                                       for _ in range(n_layers)),
                "head": mlp(width, net_arch[1:], 1, activation_fn),
            })
            for _ in range(n_critics)
        )

    @property
    def first_layers(self) -> list[nn.Module]:
        """Critic k's first layer, the embedding of node j's ``[s_j, a_j]`` (``share_critic_layer``)."""
        return [net["embed"] for net in self.nets]

    def forward(self, s: th.Tensor, a: th.Tensor, detach_others: bool = False,
                neighbors: th.Tensor | None = None) -> th.Tensor:
        """``Q_g (n_critics, B, N)``. With ``detach_others`` ``Q_g(s_i, a)`` reads the other agents' nodes
        detached, so its gradient reaches ``a_i`` only (MAAC's policy-gradient rule). With ``neighbors``
        (``GraphPolicy.critic_neighbors``) node i reads its neighbours' nodes only."""
        out = []
        for net, x in zip(self.nets, critic_inputs(s, a, n=len(self.nets))):  # (B, N, H + A): actions as nodes
            h = net["embed"](x)
            for layer in net["graph"]:
                h = layer(h, detach_others, neighbors)
            out.append(net["head"](h).squeeze(-1))
        return th.stack(out)


class GraphPolicy(AgentLayoutMixin, BasePolicy):
    """MAGAC's policy: state encoder (eq. 8 + Algorithm 1), actor, local and global twin critics, targets.

    Nothing here depends on N: the agent layout (``set_agent_layout``) is runtime state, so a model
    trained with 3 agents runs with 10 when the class observation sizes match.

    ``encoder_mode`` says which loss trains the shared encoder. ``"critic"`` (default): the critic
    losses, the actor reads detached features (the SAC-AE / DrQ pattern); ``"actor"``: the actor loss
    only, the critics read detached features (SB3's ``share_features_extractor=True``); ``"separate"``:
    the actor and the critics each own an encoder. Measured on cover-3 (K=3, 15k env steps, one update per
    env step; docs/results.md): "critic" -127.6, "actor" -131.4, "separate" -125.7 (random: -150). The
    critic losses beat the actor loss, hence the default; "separate" was within noise of "critic" and
    costs a second encoder pass.

    :param class_obs_dims: unpadded observation size per agent class (filled in from the env).
    :param hidden_dim: width of ``h_i`` and ``s_i``.
    :param n_graph_layers: K of Algorithm 1 (the paper: 3).
    :param aggregation: "mean" (the paper), "max", "sum", "attention" (``AttentionAggregation``) or
        "edge" (``aggregate_edges``: a nonlinearity per pair before the mean).
    :param critic_aggregation: the global critic's aggregation over the others' ``[s_j, a_j]``
        (default: ``aggregation``).
    :param attention_heads: heads of the "attention" aggregation.
    :param net_arch: hidden sizes of the actor and critic heads.
    :param critic_graph_layers: graph layers of the global critic's action graph.
    :param encoder_init: "orthogonal" (default, see ``orthogonal_init``) or PyTorch's "default".
    :param residual: residual graph layers (``h <- h + sigma(W_f [h, agg])``), see ``GraphLayer``.
    :param skip: actor and critics read ``[h_i, s_i]``, the agent's own encoding (eq. 8) beside its graph
        state (Algorithm 1), instead of ``s_i`` alone.
    :param share_critic_encoder: the twin critics (global and local, critic k of each) read one encoder
        (default, the paper's Figure 2) or, ``False``, each its own (``PerCriticEncoder``), as SAC's twins
        own their whole networks. ``False`` needs ``encoder_mode="separate"`` (the actor keeps its own).
    :param critic_encoder: ``False``: the critics read the raw observations (``make_raw_observations``;
        MASAC's: every agent's, concatenated), so the first layer of each critic sees ``[o_j, a_j]`` as
        SAC's does (the global critic's graph, if any, then mixes those embeddings); needs
        ``encoder_mode="separate"``: the encoder and its graph (K) are the actor's alone.
    :param graph_neighbors: not the paper's, an option: the state encoder's graph (Algorithm 1) joins each
        agent to its ``k`` nearest agents (by the positions at ``position_slice`` of the observations) instead
        of every other agent: agent i aggregates the messages of the agents it sees with mpe2's
        ``num_agent_neighbors=k``. ``None`` (default): the paper's complete graph. The global critic's action
        graph (``critic_graph_layers``) has its own, ``critic_graph_neighbors``.
    :param critic_graph_neighbors: not the paper's, an option: the global critic's action graph joins node i's
        ``[s_i, a_i]`` to its k nearest agents' ``[s_j, a_j]`` only (by the same positions), so ``Q_g(s_i, a)``
        reads the actions of the agents that i sees; ``None`` (default): every other agent's.
    :param position_slice: ``[start, stop)`` of the agent's own position in its observation (mpe2's
        ``[velocity, position, ...]``: ``[2, 4]``); read only with ``graph_neighbors``.
    :param share_critic_layer: local critic k's first layer is global critic k's embedding of
        ``[s_j, a_j]`` (one layer trained by eqs. 14 and 16), as the critics' shared encoder is with
        ``critic_encoder=True`` but with the action inside; needs ``net_arch`` and the graph's global critic.
    """

    def __init__(self, observation_space: spaces.Box, action_space: spaces.Box, lr_schedule: Schedule,
                 class_obs_dims: Sequence[int] | None = None, hidden_dim: int = 128, n_graph_layers: int = 3,
                 aggregation: str = "mean", net_arch: Sequence[int] = (128, 128),
                 activation_fn: type[nn.Module] = nn.ReLU, encoder_mode: str = "critic", n_critics: int = 2,
                 critic_graph_layers: int = 1, encoder_init: str = "orthogonal", residual: bool = False,
                 skip: bool = False, critic_aggregation: str | None = None, attention_heads: int = 4,
                 share_critic_encoder: bool = True, critic_encoder: bool = True, share_critic_layer: bool = False,
                 graph_neighbors: int | None = None, position_slice: Sequence[int] = (2, 4),
                 critic_graph_neighbors: int | None = None, optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
                 optimizer_kwargs: dict[str, Any] | None = None, use_sde: bool = False) -> None:
        super().__init__(observation_space, action_space, optimizer_class=optimizer_class,
                         optimizer_kwargs=optimizer_kwargs, squash_output=True)
        if use_sde:
            raise ValueError("GraphPolicy does not support gSDE (use_sde=True)")
        if encoder_mode not in ENCODER_MODES:
            raise ValueError(f"unknown encoder_mode {encoder_mode!r}; use one of {ENCODER_MODES}")
        if not share_critic_encoder and encoder_mode != "separate":
            raise ValueError(f"share_critic_encoder=False needs encoder_mode='separate' (got {encoder_mode!r}): "
                             "with one encoder per critic the actor cannot reuse the critics' features")
        if not critic_encoder and encoder_mode != "separate":
            raise ValueError(f"critic_encoder=False needs encoder_mode='separate' (got {encoder_mode!r}): the "
                             "critics then read the raw observations and the encoder is the actor's alone")
        if share_critic_layer and not net_arch:
            raise ValueError("share_critic_layer=True needs a hidden layer in net_arch (the shared first layer)")
        obs_dim = int(np.prod(observation_space.shape))
        self.class_obs_dims = list(class_obs_dims or [obs_dim])
        if max(self.class_obs_dims) > obs_dim:
            raise ValueError(f"class_obs_dims {self.class_obs_dims} exceed the observation size {obs_dim}")
        for name, how in (("aggregation", aggregation), ("critic_aggregation", critic_aggregation)):
            if how is not None and how not in AGGREGATIONS:  # also when no graph layer would use it
                raise ValueError(f"unknown {name} {how!r}; use one of {AGGREGATIONS}")
        self.hidden_dim, self.n_graph_layers, self.aggregation = hidden_dim, n_graph_layers, aggregation
        self.net_arch, self.activation_fn, self.encoder_mode = list(net_arch), activation_fn, encoder_mode
        self.n_critics, self.critic_graph_layers, self.encoder_init = n_critics, critic_graph_layers, encoder_init
        self.residual, self.skip = residual, skip
        self.critic_aggregation, self.attention_heads = critic_aggregation, attention_heads
        self.share_critic_encoder, self.critic_encoder = share_critic_encoder, critic_encoder
        self.share_critic_layer = share_critic_layer
        # graph_neighbors is checked by the StateEncoder that reads it (make_encoder)
        check_graph_neighbors(critic_graph_neighbors, position_slice, self.class_obs_dims, "critic_graph_neighbors")
        self.graph_neighbors, self.position_slice = graph_neighbors, list(position_slice)
        self.critic_graph_neighbors = critic_graph_neighbors
        action_dim = int(np.prod(action_space.shape))

        # the critics' (and, unless "separate", the actor's) encoder
        self.encoder = self.make_encoder() if critic_encoder else self.make_raw_observations()
        if not share_critic_encoder and critic_encoder:
            self.encoder = PerCriticEncoder([self.encoder, *(self.make_encoder() for _ in range(n_critics - 1))])
        self.actor_encoder = self.make_encoder() if encoder_mode == "separate" else None
        features = self.encoder.features_dim
        actor_features = (self.actor_encoder if self.actor_encoder is not None else self.encoder).features_dim
        self.actor = GraphActor(actor_features, action_dim, self.net_arch, activation_fn)
        # the local critic first: the seeded initialisation order of every model trained before the option
        self.local_critic = LocalCritic(features, action_dim, self.net_arch, activation_fn, n_critics)
        self.global_critic = self.make_global_critic(features, action_dim)
        if share_critic_layer:
            if not isinstance(self.global_critic, GlobalCritic):
                raise ValueError(f"share_critic_layer=True needs the graph's global critic, not "
                                 f"{type(self.global_critic).__name__} (its first layer reads every agent)")
            self.local_critic = LocalCritic(features, action_dim, self.net_arch, activation_fn, n_critics,
                                            self.global_critic.first_layers)
        self.encoder_target = copy.deepcopy(self.encoder).requires_grad_(False)
        self.local_critic_target = copy.deepcopy(self.local_critic).requires_grad_(False)
        self.global_critic_target = copy.deepcopy(self.global_critic).requires_grad_(False)

        actor_params = list(self.actor.parameters())
        critic_params = [*self.local_critic.parameters(), *self.global_critic.parameters()]
        if encoder_mode == "critic":
            critic_params += list(self.encoder.parameters())
        elif encoder_mode == "actor":
            actor_params += list(self.encoder.parameters())
        else:
            actor_params += list(self.actor_encoder.parameters())
            critic_params += list(self.encoder.parameters())
        critic_params = list(dict.fromkeys(critic_params))  # a shared first layer once (share_critic_layer)
        self.actor_optimizer = optimizer_class(actor_params, lr=lr_schedule(1), **self.optimizer_kwargs)
        self.critic_optimizer = optimizer_class(critic_params, lr=lr_schedule(1), **self.optimizer_kwargs)
        self.set_agent_layout([0])

    # ----- the parts a subclass may swap (MASAC's "no graph" ablation does) ------------------------
    def make_encoder(self) -> nn.Module:
        """The state encoder, ``(B, N, D) -> (B, N, H)`` with ``features_dim``: eq. 8 + Algorithm 1."""
        return StateEncoder(self.class_obs_dims, self.hidden_dim, self.n_graph_layers, self.activation_fn,
                            self.aggregation, init=self.encoder_init, residual=self.residual, skip=self.skip,
                            attention_heads=self.attention_heads, graph_neighbors=self.graph_neighbors,
                            position_slice=self.position_slice)

    def make_raw_observations(self) -> nn.Module:
        """What the critics read with ``critic_encoder=False``: the observations as they are."""
        return RawObservations(int(np.prod(self.observation_space.shape)))

    def make_global_critic(self, features_dim: int, action_dim: int) -> nn.Module:
        """The twin global critics ``Q_g(s_i, a)``, ``-> (n_critics, B, N)``: an action graph here."""
        return GlobalCritic(features_dim, action_dim, self.net_arch, self.activation_fn, self.n_critics,
                            self.critic_graph_layers, self.critic_aggregation or self.aggregation,
                            self.attention_heads)

    # ----- features ------------------------------------------------------------------------------
    def critic_features(self, obs: th.Tensor) -> th.Tensor:
        """``s`` for the critics, ``(B, N, D) -> (B, N, H)``; carries a gradient only in "critic"/"separate"."""
        s = self.encoder(obs, self.class_index)
        return s.detach() if self.encoder_mode == "actor" else s

    def actor_features(self, obs: th.Tensor, critic_s: th.Tensor | None = None) -> th.Tensor:
        """``s`` for the actor, reusing the critics' encoder pass ``critic_s`` when the encoder is shared."""
        if self.actor_encoder is not None:
            return self.actor_encoder(obs, self.class_index)
        if critic_s is None:
            critic_s = self.encoder(obs, self.class_index)
        return critic_s.detach() if self.encoder_mode == "critic" else critic_s

    @property
    def per_agent_features(self) -> bool:
        """Whether the actor's and the critics' features of agent j read agent j's observation alone (no
        graph layer in the encoders), so a batch may mix steps across agents (``local_batch="per_agent"``)."""
        return self.n_graph_layers == 0

    @property
    def global_critic_shares_weights(self) -> bool:
        """Whether the global critic's loss (eq. 15) trains weights that the local critic or the actor read:
        the critics' shared encoder (trained by the critic losses unless ``encoder_mode="actor"``; with
        ``critic_encoder=False`` there is none) or, with ``share_critic_layer``, the local critics' first layer."""
        shared_encoder = self.critic_encoder and self.encoder_mode != "actor"
        return shared_encoder or self.share_critic_layer

    def frozen_critics(self) -> contextlib.AbstractContextManager[None]:
        """No weight gradients for the critics inside (the actor loss needs only ``dQ/da``)."""
        return frozen([self.local_critic, self.global_critic])

    def critic_neighbors(self, obs: th.Tensor) -> th.Tensor | None:
        """The global critic's graph for the joint observations ``obs (B, N, D)``: each agent's
        ``critic_graph_neighbors`` nearest agents ``(B, N, k)``, or ``None`` (every other agent's)."""
        if self.critic_graph_neighbors is None or not self.critic_graph_layers:
            return None
        return observed_neighbors(obs, self.critic_graph_neighbors, self.position_slice)

    def target_features(self, obs: th.Tensor) -> th.Tensor:
        return self.encoder_target(obs, self.class_index)

    # ----- SB3 policy API ------------------------------------------------------------------------
    def forward(self, obs: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        return self._predict(obs, deterministic=deterministic)

    def _actor_input(self, observation: PyTorchObs) -> th.Tensor:
        obs = self.joint(observation)  # (B, N, D)
        return self.actor_features(obs) if self.actor_encoder is not None else self.encoder(obs, self.class_index)

    def _predict(self, observation: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        return self.actor(self._actor_input(observation), deterministic=deterministic).reshape(
            -1, self.actor.mu.out_features)

    def action_latent(self, observation: PyTorchObs) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        """For the slots' observations: the actor's last hidden layer ``z``, ``(slots, hidden)`` (the features of
        ``MAGAC(noise_state=...)``'s noise), and the squashed Gaussian's mean and log std before the tanh,
        ``(slots, A)`` each: ``tanh(mean + exp(log_std) * eps)`` is the policy's action for a noise ``eps``."""
        return self.actor.latent_params(self._actor_input(observation))

    def set_training_mode(self, mode: bool) -> None:
        for m in (self.encoder, self.actor, self.local_critic, self.global_critic, self.actor_encoder):
            if m is not None:
                m.train(mode)
        self.training = mode

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(class_obs_dims=self.class_obs_dims, hidden_dim=self.hidden_dim,
                    n_graph_layers=self.n_graph_layers, aggregation=self.aggregation, net_arch=self.net_arch,
                    activation_fn=self.activation_fn, encoder_mode=self.encoder_mode, n_critics=self.n_critics,
                    critic_graph_layers=self.critic_graph_layers, encoder_init=self.encoder_init,
                    residual=self.residual, skip=self.skip, critic_aggregation=self.critic_aggregation,
                    attention_heads=self.attention_heads, share_critic_encoder=self.share_critic_encoder,
                    critic_encoder=self.critic_encoder, share_critic_layer=self.share_critic_layer,
                    graph_neighbors=self.graph_neighbors, position_slice=self.position_slice,
                    critic_graph_neighbors=self.critic_graph_neighbors, optimizer_class=self.optimizer_class,
                    optimizer_kwargs=self.optimizer_kwargs)
        return data


