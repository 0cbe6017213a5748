"""The observation encoder (eq. 8) and the graph state encoder (Algorithm 1) of MAGAC.

Everything here works on joint tensors ``(B, N, ...)``: B samples (env copies) of N agents. No weight
depends on N. The fixed aggregations build no N x N tensor: aggregating over the *other* agents is O(N)
(``(sum - self) / (N - 1)`` for the mean; a top-2 for the max). ``"attention"`` (an option, not the
paper's) weighs the others by a learned softmax and ``"edge"`` (an option, not the paper's) passes each
pair (i, j) through its own nonlinearity before the mean; both are O(N^2) per sample. With
``neighbors`` (an option, not the paper's: ``nearest_neighbors``), every aggregation reads only each
node's k nearest others instead of all of them, O(N k) per sample after an N x N distance.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch as th
from torch import nn

FIXED_AGGREGATIONS = ("mean", "sum", "max")  # aggregate_others: no weights, O(N)
AGGREGATIONS = (*FIXED_AGGREGATIONS, "attention", "edge")


def aggregate_others(messages: th.Tensor, how: str = "mean") -> th.Tensor:
    """For every node i, aggregate the messages of all nodes j != i. ``(B, N, H) -> (B, N, H)``.

    A lone node (N = 1) receives zeros.
    """
    n = messages.shape[1]
    if n == 1:
        return th.zeros_like(messages)
    if how == "mean":
        return (messages.sum(dim=1, keepdim=True) - messages) / (n - 1)
    if how == "sum":
        return messages.sum(dim=1, keepdim=True) - messages
    if how == "max":
        top, idx = messages.topk(2, dim=1)  # (B, 2, H): the largest and second largest per feature
        is_argmax = idx[:, :1] == th.arange(n, device=messages.device).view(1, n, 1)  # (B, N, H)
        return th.where(is_argmax, top[:, 1:2], top[:, :1])
    raise ValueError(f"unknown aggregation {how!r}; use one of {FIXED_AGGREGATIONS}")


def aggregate_edges(senders: th.Tensor, receivers: th.Tensor, act: nn.Module) -> th.Tensor:
    """Pairwise messages, then their mean over the others: ``AGG_i = mean_{j != i} act(u_j + r_i)`` with
    ``u_j`` the sender's and ``r_i`` the receiver's linear term, i.e. ``act(W [h_i, h_j] + b)`` per edge.
    ``(B, N, H), (B, N, H) -> (B, N, H)``; builds one ``(B, N, N, H)`` tensor. A lone node receives zeros.
    ``act`` acts elementwise (SB3's activations do), so the sum over every j less the pair (i, i) is the
    sum over j != i: no masked copy of the pairs (about 2x faster forward + backward at N = 3 and 10,
    ``benchmarks/edge_aggregation.py``).

    Unlike the mean of ``W_v h_j``, which only sees the others' average, the nonlinearity acts on each
    pair, so agent i can weigh a neighbour by where it is relative to itself (an MPNN / EdgeConv message,
    Gilmer et al. 2017, Wang et al. 2019).
    """
    n = senders.shape[1]
    if n == 1:
        return th.zeros_like(senders)
    pairs = act(senders.unsqueeze(1) + receivers.unsqueeze(2))  # [b, i, j, H]
    return (pairs.sum(dim=2) - act(senders + receivers)) / (n - 1)


def nearest_neighbors(positions: th.Tensor, k: int) -> th.Tensor:
    """The graph over each node's ``k`` nearest other nodes: ``(B, N, P) -> (B, N, min(k, N - 1))`` indices j,
    nearest first (Euclidean distance between the positions; equal distances in no promised order).

    Not the paper's (its graph joins every pair): an agent then hears only from the agents it would see
    with mpe2's ``num_agent_neighbors=k``, as a message passed between neighbours in view.
    """
    n = positions.shape[1]
    k = min(k, n - 1)
    with th.no_grad():
        dist = th.cdist(positions, positions).masked_fill(th.eye(n, dtype=th.bool, device=positions.device),
                                                          float("inf"))
        return dist.topk(k, dim=-1, largest=False, sorted=True).indices


def observed_neighbors(obs: th.Tensor, k: int, position_slice: Sequence[int]) -> th.Tensor:
    """``nearest_neighbors`` of the joint observations ``obs (B, N, D)`` by each agent's own position,
    ``obs[..., start:stop]`` (``position_slice``): ``(B, N, min(k, N - 1))``."""
    start, stop = position_slice
    return nearest_neighbors(obs[..., start:stop], k)


def gather_neighbors(x: th.Tensor, neighbors: th.Tensor) -> th.Tensor:
    """Node j's row of ``x`` for every neighbour j of node i: ``(B, N, H), (B, N, k) -> (B, N, k, H)``."""
    rows = th.arange(x.shape[0], device=x.device).view(-1, 1, 1)
    return x[rows, neighbors]


def aggregate_neighbors(messages: th.Tensor, neighbors: th.Tensor, how: str, receivers: th.Tensor | None,
                        act: nn.Module) -> th.Tensor:
    """``aggregate_others`` (``how``) or, with ``receivers``, ``aggregate_edges`` (``act`` per pair) over each
    node's neighbours alone (``nearest_neighbors``). ``(B, N, H) -> (B, N, H)``; a node without neighbours
    (k = 0) receives zeros."""
    if neighbors.shape[-1] == 0:
        return th.zeros_like(messages)
    m = gather_neighbors(messages, neighbors)  # [b, i, slot, H]
    if receivers is not None:
        return act(m + receivers.unsqueeze(2)).mean(dim=2)
    if how == "mean":
        return m.mean(dim=2)
    if how == "sum":
        return m.sum(dim=2)
    if how == "max":
        return m.amax(dim=2)
    raise ValueError(f"unknown aggregation {how!r}; use one of {FIXED_AGGREGATIONS}")


def mlp(in_dim: int, hidden: Sequence[int], out_dim: int | None, activation_fn: type[nn.Module]) -> nn.Sequential:
    """Linear + activation for each hidden size, then an optional linear output layer."""
    sizes = [in_dim, *hidden]
    if any(not isinstance(h, int) or isinstance(h, bool) or h < 1 for h in sizes):
        raise ValueError(f"layer sizes must be whole numbers >= 1, got {sizes}: check policy_kwargs (hidden_dim, "
                         "net_arch)")
    layers: list[nn.Module] = []
    for h in hidden:
        layers += [nn.Linear(in_dim, h), activation_fn()]
        in_dim = h
    if out_dim is not None:
        layers.append(nn.Linear(in_dim, out_dim))
    return nn.Sequential(*layers)


class ObservationEncoder(nn.Module):
    """eq. 8, ``h_i = e(o_i | w_c)``: one encoder per agent class c, reading that class's unpadded slice.

    :param class_obs_dims: unpadded observation size of each class.
    """

    def __init__(self, class_obs_dims: Sequence[int], hidden_dim: int, activation_fn: type[nn.Module]) -> None:
        super().__init__()
        self.class_obs_dims = list(class_obs_dims)
        self.hidden_dim = hidden_dim
        self.encoders = nn.ModuleList(mlp(d, [hidden_dim], None, activation_fn) for d in self.class_obs_dims)

    def forward(self, obs: th.Tensor, class_index: Sequence[th.Tensor] | None = None) -> th.Tensor:
        """``obs (B, N, D_pad)`` -> ``h (B, N, H)``; ``class_index[c]`` lists the agents of class c."""
        if len(self.encoders) == 1:
            return self.encoders[0](obs[..., : self.class_obs_dims[0]])
        assert class_index is not None, "several agent classes: pass the agents of each class"
        h = obs.new_zeros(*obs.shape[:2], self.hidden_dim)
        for c, idx in enumerate(class_index):
            if len(idx):
                h[:, idx] = self.encoders[c](obs[:, idx, : self.class_obs_dims[c]])
        return h


class AttentionAggregation(nn.Module):
    """A learned weighting of the others' messages, in place of Algorithm 1's mean:
    ``AGG_i = [sum_{j != i} softmax_{j != i}(q_i^h . k_j^h / sqrt(d)) m_j^h]_h``, with ``q_i = W_q h_i``,
    ``k_j = W_k h_j`` and head h owning the slice ``h*d:(h+1)*d`` of the message (``d = dim / n_heads``).

    Graph attention (Velickovic et al. 2018) in the dot-product form of MAAC's critic (Iqbal & Sha 2019).
    The weights sum to one over j != i, so with equal scores it *is* the mean. ``(B, N, H) -> (B, N, H)``.

    Two ways to the same numbers: broadcast products for a few agents, batched matmuls for many (one
    forward + backward, B=256, H=64, 4 heads, one thread: N=3 1.3 ms vs 3.6 ms, N=10 19 ms vs 13 ms).
    """

    BROADCAST_MAX_AGENTS = 5

    def __init__(self, dim: int, n_heads: int) -> None:
        super().__init__()
        if n_heads < 1 or dim % n_heads:
            raise ValueError(f"attention: the width {dim} is not a multiple of attention_heads {n_heads}")
        self.n_heads, self.head_dim = n_heads, dim // n_heads
        self.query = nn.Linear(dim, dim, bias=False)
        self.key = nn.Linear(dim, dim, bias=False)

    def _heads(self, x: th.Tensor) -> th.Tensor:
        """``(B, N, n_heads * d) -> (B, N, n_heads, d)``."""
        return x.reshape(*x.shape[:2], self.n_heads, self.head_dim)

    def _scores_weights(self, h: th.Tensor, broadcast: bool, others: th.Tensor | None = None) -> th.Tensor:
        """The weights in the layout of each path: ``(B, N, N, heads)`` (broadcast) or ``(B, heads, N, N)``.
        The keys read ``others`` (default ``h``)."""
        n = h.shape[1]
        q, k = self._heads(self.query(h)), self._heads(self.key(h if others is None else others))
        eye = th.eye(n, dtype=th.bool, device=h.device)
        if broadcast:
            scores = (q.unsqueeze(2) * k.unsqueeze(1)).sum(-1)  # [b, i, j, head]
            return th.softmax(scores.masked_fill(eye.unsqueeze(-1), float("-inf")) / math.sqrt(self.head_dim), dim=2)
        scores = q.transpose(1, 2) @ k.permute(0, 2, 3, 1)  # [b, head, i, j]
        return th.softmax(scores.masked_fill(eye, float("-inf")) / math.sqrt(self.head_dim), dim=-1)

    def _broadcast(self, n: int, broadcast: bool | None) -> bool:
        return n <= self.BROADCAST_MAX_AGENTS if broadcast is None else broadcast

    def weights(self, h: th.Tensor, broadcast: bool | None = None) -> th.Tensor:
        """The attention weights ``w[b, head, i, j]``, ``(B, n_heads, N, N)``: zero on the diagonal, rows
        summing to one over j."""
        broadcast = self._broadcast(h.shape[1], broadcast)
        w = self._scores_weights(h, broadcast)
        return w.permute(0, 3, 1, 2) if broadcast else w

    def forward(self, h: th.Tensor, messages: th.Tensor, broadcast: bool | None = None,
                others: th.Tensor | None = None, neighbors: th.Tensor | None = None) -> th.Tensor:
        """``AGG (B, N, H)``: queries from ``h``, keys from ``others`` (default ``h``), values ``messages``;
        with ``neighbors`` (``nearest_neighbors``) the softmax runs over each node's neighbours alone."""
        b, n, width = messages.shape
        if n == 1 or (neighbors is not None and neighbors.shape[-1] == 0):  # a lone node receives zeros
            return th.zeros_like(messages)
        if neighbors is not None:
            q = self._heads(self.query(h)).unsqueeze(2)  # [b, i, 1, head, d]
            keys = gather_neighbors(self.key(h if others is None else others), neighbors)
            k = keys.view(b, n, -1, self.n_heads, self.head_dim)  # [b, i, slot, head, d]
            w = th.softmax((q * k).sum(-1) / math.sqrt(self.head_dim), dim=2)  # [b, i, slot, head]
            m = gather_neighbors(messages, neighbors).view(b, n, -1, self.n_heads, self.head_dim)
            return (w.unsqueeze(-1) * m).sum(2).reshape(b, n, width)
        broadcast = self._broadcast(n, broadcast)
        w, m = self._scores_weights(h, broadcast, others), self._heads(messages)  # m: (B, N, heads, d)
        out = (w.unsqueeze(-1) * m.unsqueeze(1)).sum(2) if broadcast else (w @ m.transpose(1, 2)).transpose(1, 2)
        return out.reshape(b, n, width)  # out: (B, N, heads, d)


class GraphLayer(nn.Module):
    """One iteration of Algorithm 1: ``h_i <- sigma(W_f [h_i, AGG_{j != i} W_v h_j])``.

    With ``residual=True`` the layer adds its input back, ``h_i <- h_i + sigma(...)``, so an agent's own
    encoding survives K rounds of averaging with the others (an option; off by default, as in the paper).
    ``aggregation="attention"`` replaces the mean by ``AttentionAggregation`` (``attention_heads`` heads);
    ``aggregation="edge"`` by ``aggregate_edges``, the mean of ``sigma(W_v h_j + W_u h_i)`` over j != i.
    """

    def __init__(self, in_dim: int, out_dim: int, activation_fn: type[nn.Module], aggregation: str,
                 residual: bool = False, attention_heads: int = 4) -> None:
        super().__init__()
        if aggregation not in AGGREGATIONS:
            raise ValueError(f"unknown aggregation {aggregation!r}; use one of {AGGREGATIONS}")
        if residual and in_dim != out_dim:
            raise ValueError("a residual graph layer needs in_dim == out_dim")
        self.W_v = nn.Linear(in_dim, in_dim)
        self.W_f = nn.Linear(2 * in_dim, out_dim)
        self.act = activation_fn()
        self.aggregation, self.residual = aggregation, residual
        self.attention = AttentionAggregation(in_dim, attention_heads) if aggregation == "attention" else None
        self.W_u = nn.Linear(in_dim, in_dim, bias=False) if aggregation == "edge" else None  # the receiver's term

    def forward(self, h: th.Tensor, detach_others: bool = False, neighbors: th.Tensor | None = None) -> th.Tensor:
        """One round. With ``detach_others`` the messages (and attention keys) read ``h.detach()``: node i's
        output then carries a gradient to its own input ``h_i`` only. With ``neighbors``
        (``nearest_neighbors``, ``(B, N, k)``) node i aggregates its k neighbours' messages, not all others'."""
        src = h.detach() if detach_others else h
        messages = self.W_v(src)
        if self.attention is not None:
            agg = self.attention(h, messages, others=src, neighbors=neighbors)
        elif neighbors is not None:
            receivers = self.W_u(h) if self.W_u is not None else None
            agg = aggregate_neighbors(messages, neighbors, self.aggregation, receivers, self.act)
        elif self.W_u is not None:
            agg = aggregate_edges(messages, self.W_u(h), self.act)
        else:
            agg = aggregate_others(messages, self.aggregation)  # (B, N, H)
        out = self.act(self.W_f(th.cat([h, agg], dim=-1)))
        return h + out if self.residual else out


class GraphStateEncoder(nn.Module):
    """Algorithm 1: K graph layers over the agents' encodings; ``s_i = h_i^K``. ``(B, N, H) -> (B, N, H)``."""

    def __init__(self, dim: int, n_layers: int, activation_fn: type[nn.Module], aggregation: str,
                 residual: bool = False, attention_heads: int = 4) -> None:
        super().__init__()
        self.layers = nn.ModuleList(GraphLayer(dim, dim, activation_fn, aggregation, residual, attention_heads)
                                    for _ in range(n_layers))

    def forward(self, h: th.Tensor, neighbors: th.Tensor | None = None) -> th.Tensor:
        for layer in self.layers:
            h = layer(h, neighbors=neighbors)
        return h


def orthogonal_init(module: nn.Module, gain: float = 2**0.5) -> None:
    """Orthogonal weights (``gain`` sqrt(2) for ReLU), zero biases, on every Linear inside ``module``.

    PyTorch's default Linear init shrinks the signal by about 6x per ReLU layer; through the 1 + K layers
    of the state encoder (K = 3) the features of different agents became almost equal and MAGAC learned
    slower than a plain MLP (measured on cover-3, see docs/results.md). Orthogonal init keeps their scale.
    """
    for m in module.modules():
        if isinstance(m, nn.Linear):
            nn.init.orthogonal_(m.weight, gain=gain)
            if m.bias is not None:
                nn.init.zeros_(m.bias)


def check_graph_neighbors(graph_neighbors: int | None, position_slice: Sequence[int],
                          class_obs_dims: Sequence[int], name: str = "graph_neighbors") -> None:
    """A neighbour graph (``StateEncoder``'s, or the global critic's, ``name``): k a whole number >= 1 (or None,
    the complete graph) and, where there is one, the position slice ``[start, stop)`` inside every class's
    observation (never read, so never checked, without a neighbour graph)."""
    if graph_neighbors is None:
        return
    if isinstance(graph_neighbors, bool) or not isinstance(graph_neighbors, int) or graph_neighbors < 1:
        raise ValueError(f"{name} must be a whole number >= 1 (each agent's k nearest agents) or None "
                         f"(every other agent, the paper's graph), got {graph_neighbors!r}")
    ok = (len(position_slice) == 2 and all(isinstance(i, int) and not isinstance(i, bool) for i in position_slice)
          and 0 <= position_slice[0] < position_slice[1] <= min(class_obs_dims))
    if not ok:
        raise ValueError(f"position_slice must be [start, stop) of the agent's own position in its observation, "
                         f"inside every class's observation (sizes {list(class_obs_dims)}), got "
                         f"{list(position_slice)}; mpe2's observations start [velocity (2), position (2)]: [2, 4]")


class StateEncoder(nn.Module):
    """Figure 2's front end: observation encoder (eq. 8) then graph state encoder (Algorithm 1).

    With ``graph_neighbors=k`` (an option, not the paper's) the graph joins each agent to its k nearest
    agents only, by the positions at ``position_slice`` of the raw observations (``nearest_neighbors``).
    """

    def __init__(self, class_obs_dims: Sequence[int], hidden_dim: int, n_graph_layers: int,
                 activation_fn: type[nn.Module], aggregation: str, init: str = "orthogonal",
                 residual: bool = False, skip: bool = False, attention_heads: int = 4,
                 graph_neighbors: int | None = None, position_slice: Sequence[int] = (2, 4)) -> None:
        super().__init__()
        check_graph_neighbors(graph_neighbors, position_slice, class_obs_dims)
        self.graph_neighbors, self.position_slice = graph_neighbors, tuple(position_slice)
        self.obs_encoder = ObservationEncoder(class_obs_dims, hidden_dim, activation_fn)
        self.graph = GraphStateEncoder(hidden_dim, n_graph_layers, activation_fn, aggregation, residual,
                                       attention_heads)
        self.skip = skip
        self.features_dim = 2 * hidden_dim if skip else hidden_dim
        if init == "orthogonal":
            orthogonal_init(self)
        elif init != "default":
            raise ValueError(f"unknown init {init!r}; use 'orthogonal' or 'default'")

    def forward(self, obs: th.Tensor, class_index: Sequence[th.Tensor] | None = None) -> th.Tensor:
        """``(B, N, D) -> (B, N, F)``: ``s_i``, or ``[h_i, s_i]`` with ``skip`` (F = 2H)."""
        h = self.obs_encoder(obs, class_index)
        neighbors = None
        if self.graph_neighbors is not None and len(self.graph.layers):
            neighbors = observed_neighbors(obs, self.graph_neighbors, self.position_slice)
        s = self.graph(h, neighbors)
        return th.cat([h, s], dim=-1) if self.skip else s


class RawObservations(nn.Module):
    """No encoder: the (padded) observations as they are, ``(B, N, D) -> (B, N, D)``. A critic on it sees
    ``[o_j, a_j]`` in its first layer, as SAC's critic sees ``[o, a]``, instead of ``[s_j, a_j]`` after an
    encoder layer that the action never enters (``GraphPolicy(critic_encoder=False)``)."""

    def __init__(self, obs_dim: int) -> None:
        super().__init__()
        self.features_dim = int(obs_dim)

    def forward(self, obs: th.Tensor, class_index: Sequence[th.Tensor] | None = None) -> th.Tensor:
        return obs


class PerCriticEncoder(nn.Module):
    """One encoder per twin critic, as SAC's twins own their whole networks: ``(B, N, D) -> (k, B, N, F)``.

    Twin critics on one shared encoder see the same features, so their errors are more alike and the
    ``min`` over them (eqs. 14, 16) corrects less of the overestimation it is there for (TD3's argument).
    Measured on cover-10 (docs/results.md, session 20, probe E1): no gain there.
    """

    def __init__(self, encoders: Sequence[nn.Module]) -> None:
        super().__init__()
        self.encoders = nn.ModuleList(encoders)
        self.features_dim = encoders[0].features_dim

    def forward(self, obs: th.Tensor, class_index: Sequence[th.Tensor] | None = None) -> th.Tensor:
        return th.stack([e(obs, class_index) for e in self.encoders])


def critic_inputs(s: th.Tensor, *rest: th.Tensor, n: int) -> list[th.Tensor]:
    """The ``n`` twin critics' inputs ``[s_k, *rest]``: ``s[k]`` from a ``PerCriticEncoder`` (4 dims), else
    the shared ``s``, concatenated once for all of them."""
    if s.dim() == 4:
        return [th.cat([s[k], *rest], dim=-1) for k in range(n)]
    return [th.cat([s, *rest], dim=-1)] * n

