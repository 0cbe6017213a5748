"""MAGAC and GraphPolicy: the paper's equations, the graph's invariances, and SB3 behaviour."""

from __future__ import annotations

import copy
import importlib
import subprocess
import sys
import warnings
from functools import partial
from pathlib import Path

import numpy as np
import pytest
import torch as th
from helpers import PO, fixed_batch, seeded_model

from sb3_magac import MAGAC, MASAC
from sb3_magac.common.graph import (
    AttentionAggregation,
    GraphLayer,
    aggregate_edges,
    aggregate_others,
    nearest_neighbors,
)
from sb3_magac.common.noise import StateNoise, colored_noise
from sb3_magac.magac.magac import td_loss
from sb3_magac.magac.policies import GlobalCritic
from sb3_magac.masac.policies import ConcatCritic
from sb3_magac.wrappers import MultiAgentVecEnv, make_vec_env, mpe2_module

SMALL = {"hidden_dim": 32, "net_arch": [32, 32]}
small_model = partial(seeded_model, MAGAC, "GraphPolicy", SMALL, n_envs=1, learning_starts=100)


@pytest.mark.parametrize("how", ["mean", "sum", "max"])
def test_aggregate_others_matches_brute_force(how: str) -> None:
    m = th.randn(4, 5, 3)
    got = aggregate_others(m, how)
    for i in range(5):
        others = th.cat([m[:, :i], m[:, i + 1:]], dim=1)
        want = {"mean": others.mean(1), "sum": others.sum(1), "max": others.max(1).values}[how]
        assert th.allclose(got[:, i], want, atol=1e-6)
    assert th.equal(aggregate_others(m[:, :1], how), th.zeros_like(m[:, :1]))


def test_edge_aggregation_matches_brute_force_and_sees_pairs() -> None:
    u, r, act = th.randn(4, 5, 3), th.randn(4, 5, 3), th.nn.ReLU()
    got = aggregate_edges(u, r, act)
    for i in range(5):
        want = th.stack([act(u[:, j] + r[:, i]) for j in range(5) if j != i], dim=1).mean(1)
        assert th.allclose(got[:, i], want, atol=1e-6)
    assert th.equal(aggregate_edges(u[:, :1], r[:, :1], act), th.zeros_like(u[:, :1]))
    # two neighbour sets with the same mean message: the mean aggregation cannot tell them apart, the
    # pairwise nonlinearity can
    a = th.tensor([[[0.0], [1.0], [-1.0]]])
    b = th.tensor([[[0.0], [0.0], [0.0]]])
    assert th.allclose(aggregate_others(a, "mean")[:, 0], aggregate_others(b, "mean")[:, 0])
    assert not th.allclose(aggregate_edges(a, a, act)[:, 0], aggregate_edges(b, b, act)[:, 0])


def test_attention_weights_the_others_and_reduces_to_the_mean() -> None:
    th.manual_seed(0)
    att, h, m = AttentionAggregation(8, 2), th.randn(3, 4, 8), th.randn(3, 4, 8)
    w = att.weights(h)  # (B, heads, N, N)
    assert th.allclose(w.sum(-1), th.ones(3, 2, 4)) and w.diagonal(dim1=-2, dim2=-1).abs().max() == 0
    assert w.std() > 0.05  # learned scores: not the mean already
    want = th.einsum("bhij,bjhd->bihd", w, m.view(3, 4, 2, 4)).reshape(3, 4, 8)
    assert th.allclose(att(h, m), want, atol=1e-6)
    assert th.allclose(att(h, m, broadcast=False), want, atol=1e-6)  # both code paths, same numbers
    assert th.allclose(att.weights(h, broadcast=False), w, atol=1e-6)
    th.nn.init.zeros_(att.query.weight)  # equal scores: exactly Algorithm 1's mean over j != i
    assert th.allclose(att(h, m), aggregate_others(m, "mean"), atol=1e-6)
    assert th.equal(att(h[:, :1], m[:, :1]), th.zeros_like(m[:, :1]))
    with pytest.raises(ValueError, match="multiple of attention_heads"):
        AttentionAggregation(6, 4)


def test_nearest_neighbors_graph() -> None:
    """``graph_neighbors``: each node's k nearest others, nearest first; with k = N - 1 every aggregation is
    the complete graph's, with k < N a node's output does not read the nodes outside its neighbourhood."""
    pos = th.tensor([[[0.0, 0.0], [1.0, 0.0], [3.0, 0.0], [0.0, -0.5]]])
    assert nearest_neighbors(pos, 2).tolist() == [[[3, 1], [0, 3], [1, 0], [0, 1]]]
    assert nearest_neighbors(pos, 9).shape == (1, 4, 3)  # k above N - 1: every other node
    assert nearest_neighbors(pos[:, :1], 2).shape == (1, 1, 0)
    th.manual_seed(0)
    h, positions = th.randn(3, 5, 8), th.randn(3, 5, 2)
    for how in ("mean", "sum", "max", "edge", "attention"):
        layer = GraphLayer(8, 8, th.nn.ReLU, how, attention_heads=2)
        full = nearest_neighbors(positions, 4)
        assert th.allclose(layer(h, neighbors=full), layer(h), atol=1e-5), how
        near = nearest_neighbors(positions, 1)
        out = layer(h, neighbors=near)
        keep = th.zeros(3, 5, dtype=th.bool)
        keep[:, 0] = True
        keep[th.arange(3), near[:, 0, 0]] = True  # node 0 and its neighbour stay, the other three move
        moved = th.where(keep.unsqueeze(-1), h, h + 5.0)
        assert th.allclose(layer(moved, neighbors=near)[:, 0], out[:, 0], atol=1e-5), how
        nudged = h.clone()
        nudged[th.arange(3), near[:, 0, 0]] += 5.0  # node 0's neighbour: its output moves
        assert not th.allclose(layer(nudged, neighbors=near)[:, 0], out[:, 0], atol=1e-3), how
        lone = layer(h[:, :1], neighbors=nearest_neighbors(positions[:, :1], 1))
        assert th.allclose(lone, layer(h[:, :1]))  # no neighbour: zeros aggregated, as a lone node's


def test_global_critic_on_the_nearest_agents_reads_their_actions_only() -> None:
    """``critic_graph_neighbors=1``: ``Q_g(s_0, a)`` moves with the action of agent 0's nearest agent and not
    with the third agent's; ``train()`` builds that graph from the batch (a short ``learn`` runs)."""
    model = small_model(policy_kwargs={**SMALL, "critic_graph_layers": 1, "critic_aggregation": "edge",
                                       "critic_graph_neighbors": 1})
    p = model.policy
    obs = th.as_tensor(model.env.reset(), dtype=th.float32).view(1, 3, -1)
    graph = p.critic_neighbors(obs)
    assert graph.shape == (1, 3, 1)
    near = int(graph[0, 0, 0])
    far = 3 - near  # agents 1 and 2: the one that is not agent 0's neighbour
    with th.no_grad():
        s, a = p.critic_features(obs), th.zeros(1, 3, 5)
        q = p.global_critic(s, a, neighbors=graph)[:, 0, 0]
        moved_far, moved_near = a.clone(), a.clone()
        moved_far[0, far], moved_near[0, near] = 1.0, 1.0
        assert th.allclose(p.global_critic(s, moved_far, neighbors=graph)[:, 0, 0], q)
        assert not th.allclose(p.global_critic(s, moved_near, neighbors=graph)[:, 0, 0], q)
        assert not th.allclose(p.global_critic(s, moved_far)[:, 0, 0], q)  # the complete graph reads it
    model.learn(150)
    assert model.logger.name_to_value["train/global_critic_loss"] > 0


def test_graph_neighbors_is_checked() -> None:
    """Bad ``graph_neighbors`` / ``position_slice`` values name the fix; MASAC, with no graph, refuses it."""
    for bad, match in (({"graph_neighbors": 0}, "graph_neighbors must be a whole number >= 1"),
                       ({"graph_neighbors": True}, "graph_neighbors must be a whole number >= 1"),
                       ({"graph_neighbors": 2, "position_slice": [2, 99]}, r"position_slice must be .*\[2, 4\]"),
                       ({"graph_neighbors": 2, "position_slice": [3, 3]}, "position_slice must be")):
        with pytest.raises(ValueError, match=match):
            small_model(policy_kwargs={**SMALL, **bad})
    from gymnasium import spaces

    from sb3_magac.magac.policies import GraphPolicy
    tiny = spaces.Box(-1, 1, (3,)), spaces.Box(-1, 1, (2,))  # no room for a position at [2, 4)
    GraphPolicy(*tiny, lambda _: 1e-3)  # no neighbour graph: the position slice is never read, nor checked
    with pytest.raises(ValueError, match="position_slice must be"):
        GraphPolicy(*tiny, lambda _: 1e-3, graph_neighbors=1)
    with pytest.raises(ValueError, match="critic_graph_neighbors must be a whole number >= 1"):
        small_model(policy_kwargs={**SMALL, "critic_graph_neighbors": -1})
    for key in ("graph_neighbors", "critic_graph_neighbors"):
        with pytest.raises(ValueError, match=f"{key}=2: MASAC has no graph to restrict"):
            seeded_model(MASAC, "MASACPolicy", {**SMALL, key: 2})


def test_attention_global_critic_is_equivariant_and_reads_the_others_actions() -> None:
    th.manual_seed(0)
    critic = GlobalCritic(8, 2, [16, 16], th.nn.ReLU, n_critics=2, n_layers=1, aggregation="attention",
                          attention_heads=4)
    s, a = th.randn(5, 3, 8), th.rand(5, 3, 2) * 2 - 1
    q, perm = critic(s, a), th.tensor([2, 0, 1])
    assert q.shape == (2, 5, 3)
    assert th.allclose(critic(s[:, perm], a[:, perm]), q[:, :, perm], atol=1e-5)
    a2 = a.clone()
    a2[:, 1] = -a2[:, 1]  # agent 1 acts otherwise: agent 0's Q_g(s_0, a) must change
    assert (critic(s, a2)[:, :, 0] - q[:, :, 0]).abs().max() > 1e-4


@pytest.mark.parametrize("critic", ["mean", "attention", "edge", "concat"])
def test_detach_others_sends_the_actor_gradient_to_the_own_action_only(critic: str) -> None:
    th.manual_seed(0)
    if critic == "concat":
        net = ConcatCritic(8, 2, 3, [16, 16], th.nn.ReLU, n_critics=2)
    else:
        net = GlobalCritic(8, 2, [16, 16], th.nn.ReLU, n_critics=2, n_layers=2, aggregation=critic)
    s = th.randn(4, 3, 8)
    for detach in (False, True):
        a = (th.rand(4, 3, 2) * 2 - 1).requires_grad_(True)
        q = net(s, a, detach_others=detach)
        (grad,) = th.autograd.grad(q[:, :, 0].sum(), a)  # d Q_g(s_0, a) / d a
        assert grad[:, 0].abs().max() > 1e-4  # the own action always moves Q_g(s_0, .)
        assert (grad[:, 1:].abs().max() == 0) == detach  # the others' only without detach_others
        assert th.allclose(q, net(s, a))  # the values are the same either way


@pytest.mark.parametrize("extra", [{"aggregation": "mean"}, {"aggregation": "max"}, {"aggregation": "sum"},
                                   {"aggregation": "attention", "n_graph_layers": 2},
                                   {"aggregation": "edge", "n_graph_layers": 2},
                                   {"skip": True, "residual": True}, {"encoder_mode": "separate"},
                                   {"aggregation": "edge", "n_graph_layers": 2, "graph_neighbors": 1}])
def test_permutation_equivariance(extra: dict) -> None:
    model = small_model(policy_kwargs={**SMALL, **extra})
    obs = np.random.default_rng(0).normal(scale=3.0, size=(2 * 3, model.observation_space.shape[0])).astype(np.float32)
    perm = np.array([2, 0, 1])
    act, _ = model.predict(obs, deterministic=True)
    permuted = obs.reshape(2, 3, -1)[:, perm].reshape(6, -1)
    act_p, _ = model.predict(permuted, deterministic=True)
    np.testing.assert_allclose(act_p.reshape(2, 3, -1), act.reshape(2, 3, -1)[:, perm], atol=1e-5)
    assert np.abs(act[0] - act[1]).max() > 1e-4  # the agents really act differently


@pytest.mark.parametrize("extra", [{}, {"critic_aggregation": "attention", "critic_graph_layers": 2,
                                        "encoder_mode": "separate"},
                                   {"n_graph_layers": 1, "aggregation": "edge", "graph_neighbors": 2,
                                    "critic_graph_neighbors": 2}])
def test_size_independent_parameters_and_transfer(tmp_path, extra: dict) -> None:
    kw = {"policy_kwargs": {**SMALL, **extra}, "env_kwargs": PO}
    counts = [sum(p.numel() for p in small_model(f"cover-{n}", **copy.deepcopy(kw)).policy.parameters())
              for n in (3, 10)]
    assert counts[0] == counts[1]
    model = small_model("cover-3", **copy.deepcopy(kw))
    model.learn(300)
    model.save(tmp_path / "c3.zip")
    loaded = MAGAC.load(tmp_path / "c3.zip", env=make_vec_env("cover-6", n_envs=2, seed=1, **PO))
    assert loaded.num_agents == 6 and loaded.replay_buffer.n_agents == 6
    assert loaded.policy.critic_aggregation == extra.get("critic_aggregation")  # the zip keeps the options
    assert loaded.policy.graph_neighbors == extra.get("graph_neighbors")
    assert loaded.policy.critic_graph_neighbors == extra.get("critic_graph_neighbors")
    obs6 = loaded.env.reset()
    a6, _ = loaded.predict(obs6, deterministic=True)
    assert a6.shape == (12, 5)
    loaded.learn(60)  # trains at N = 6 from the zip
    big = make_vec_env("cover-6", n_envs=2, seed=1, **PO)
    model.set_env(big)
    obs = big.reset()
    actions, _ = model.predict(obs, deterministic=True)
    assert actions.shape == (12, 5)
    _, _, dones, _ = big.step(actions)
    model.learn(60, reset_num_timesteps=False)  # and it keeps training at N = 6


def test_set_env_refuses_other_observation_sizes() -> None:
    model = small_model("cover-3")
    with pytest.raises(ValueError, match=r"\[24\].*\[18\]"):
        model.set_env(make_vec_env("cover-4"))


@pytest.mark.parametrize("maker", ["gym", "aec", "supersuit"])
def test_env_without_layout_is_refused(maker: str) -> None:
    import gymnasium as gym

    spread = importlib.import_module(f"mpe2.{mpe2_module('simple_spread')}")
    if maker == "gym":
        env = gym.make("Pendulum-v1")
    elif maker == "aec":
        env = spread.env(continuous_actions=True)
    else:
        import supersuit as ss

        env = ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(spread.parallel_env(continuous_actions=True)),
                                    1, base_class="stable_baselines3")
    with pytest.raises(TypeError, match="aec_to_parallel" if maker == "aec" else "make_vec_env"):
        MAGAC("GraphPolicy", env)
    with pytest.raises(ValueError, match="MAGAC needs an env to size its networks.*MAGAC.load\\(path\\)"):
        MAGAC("GraphPolicy", None)


def test_a_parallel_env_is_wrapped_as_sb3_wraps_a_gym_env(tmp_path: Path) -> None:
    """SB3 wraps a bare ``gym.Env`` in a ``DummyVecEnv``; a bare PettingZoo ``ParallelEnv`` becomes one copy of
    ``MultiAgentVecEnv``, in ``__init__``, ``set_env`` and ``load``. Discrete actions are refused with the fix."""
    spread = importlib.import_module(f"mpe2.{mpe2_module('simple_spread')}")
    model = MAGAC("GraphPolicy", spread.parallel_env(N=3, continuous_actions=True), seed=0, learning_starts=10,
                  policy_kwargs=dict(SMALL))
    assert isinstance(model.env, MultiAgentVecEnv) and model.env.num_envs == 3 and model.num_agents == 3
    model.learn(30)
    assert model.num_timesteps == 30 and model.replay_buffer.size() > 0
    model.set_env(spread.parallel_env(N=3, continuous_actions=True))
    model.learn(30, reset_num_timesteps=False)
    assert model.num_timesteps == 60
    model.save(tmp_path / "m.zip")
    loaded = MAGAC.load(tmp_path / "m.zip", env=spread.parallel_env(N=3, continuous_actions=True))
    assert isinstance(loaded.env, MultiAgentVecEnv) and loaded.env.num_envs == 3
    with pytest.raises(TypeError, match=r"MAGAC needs continuous \(Box\) actions.*Discrete.*continuous_actions=True"):
        MAGAC("GraphPolicy", spread.parallel_env(N=3))


@pytest.mark.parametrize("algo", [MAGAC, MASAC])
def test_a_scenario_id_makes_the_env_as_sb3_does_with_a_gym_id(algo: type, tmp_path: Path) -> None:
    policy = "GraphPolicy" if algo is MAGAC else "MlpPolicy"
    model = algo(policy, "cover-3", seed=0, learning_starts=10, policy_kwargs=dict(SMALL))
    assert model.env.num_envs == 3 and model.num_agents == 3  # one copy, as SB3 makes one Gym env
    model.learn(30)
    assert model.num_timesteps == 30 and model.replay_buffer.size() > 0
    model.save(tmp_path / "m.zip")
    loaded = algo.load(tmp_path / "m.zip", env="cover-3")
    assert loaded.env.num_envs == 3 and loaded.num_timesteps == 30
    with pytest.raises(ValueError, match=r"\(18,\).*\(60,\).*num_agent_neighbors"):  # full observations at N = 10
        algo.load(tmp_path / "m.zip", env="cover-10")
    with pytest.raises(ValueError, match="unknown env id 'cover3'.*cover-N"):
        algo(policy, "cover3")


@pytest.mark.parametrize(("dual", "decay", "local_batch", "n_step", "expectile"),
                         [(True, 0.999, "joint", False, 0.5), (False, 0.999, "joint", False, 0.5),
                          (True, 1.0, "joint", False, 0.5), (True, 0.999, "per_agent", False, 0.5),
                          (True, 1.0, "per_agent", False, 0.5), (True, 0.999, "per_agent", True, 0.5),
                          (True, 0.999, "joint", False, 0.8), (False, 0.999, "joint", True, 0.3)])
def test_train_losses_are_the_papers_equations(dual: bool, decay: float, local_batch: str, n_step: bool,
                                               expectile: float) -> None:
    """One update against eqs. 9-16 written out; ``decay=1`` (w1 = 0) takes the path that skips Q_g in eq. 11.
    ``local_batch="per_agent"``: eqs. 13-14 and eq. 10's term on their own batch, eq. 11 as the sum of
    ``w1 (alpha log pi - Q_g)`` on the joint batch and ``w2 (alpha log pi - Q_i)`` on the per-agent one.
    ``n_step``: n-step samples, each bootstrapped with its own ``gamma^m`` (a row's, or an agent's).
    ``expectile != 0.5``: each squared TD error weighted ``2 tau`` where the target is above Q, else ``2 (1 - tau)``."""
    per_agent = local_batch == "per_agent"
    model = small_model(dual_critic=dual, ent_coef=0.05, gamma=0.9, decay=decay, local_batch=local_batch,
                        critic_expectile=expectile,
                        policy_kwargs={**SMALL, "n_graph_layers": 0} if per_agent else dict(SMALL))
    model.learn(110)  # sets up the logger; learning_starts=100 -> at most a few updates
    data = fixed_batch(model)
    local = fixed_batch(model, seed=2, per_agent=True) if per_agent else data
    if n_step:  # gamma^m, m = 1..3 steps summed
        g = th.Generator().manual_seed(3)
        data = data._replace(discounts=0.9 ** th.randint(1, 4, data.dones.shape, generator=g).float())
        local = local._replace(discounts=0.9 ** th.randint(1, 4, local.dones.shape, generator=g).float())
    model.replay_buffer.sample = lambda *a, **k: data  # type: ignore[method-assign]
    model.replay_buffer.sample_per_agent = lambda *a, **k: local  # type: ignore[method-assign]
    pre = copy.deepcopy(model.policy)
    w2 = model.local_weight
    th.manual_seed(123)
    model.train(gradient_steps=1, batch_size=8)
    logged = model.logger.name_to_value
    post, alpha, gamma = model.policy, 0.05, 0.9
    th.manual_seed(123)
    with th.no_grad():
        s, s_l = pre.encoder(data.observations), pre.encoder(local.observations)
        if not (per_agent and decay == 1.0):  # the joint batch's actor term (w1 > 0), or the one batch
            a_pi, log_pi = pre.actor.action_log_prob(s)  # first draw: the actor at s
        if per_agent:
            a_l, log_l = pre.actor.action_log_prob(s_l)
        targets = []  # (s', a', log pi(a'|s')) of the joint batch, then of the local one
        for batch in (data, local) if per_agent else (data,):
            a_next, log_next = pre.actor.action_log_prob(pre.encoder(batch.next_observations))  # at s'
            targets.append((pre.encoder_target(batch.next_observations), a_next, log_next))

        def loss(critic, target, r, batch, s, s_next, a_next, log_next):
            discount = gamma if batch.discounts is None else batch.discounts  # gamma^m for n-step samples
            y = r + discount * (1 - batch.dones) * (target(s_next, a_next).min(0).values - alpha * log_next)  # 14, 16
            def weight(q):  # 1 for the paper's squared error (expectile 0.5)
                return th.where(y > q, 2 * expectile, 2 * (1 - expectile))
            return sum(0.5 * (weight(q) * (q - y) ** 2).mean() for q in critic(s, batch.actions))  # eqs. 13 / 15

        want_g = loss(pre.global_critic, pre.global_critic_target, data.team_rewards, data, s, *targets[0])
        want_i = loss(pre.local_critic, pre.local_critic_target, local.individual_rewards, local, s_l,
                      *targets[-1])
        if per_agent:
            want_actor = w2 * (alpha * log_l - post.local_critic(s_l, a_l).min(0).values).mean()
            if decay < 1.0:
                want_actor += (1 - w2) * (alpha * log_pi - post.global_critic(s, a_pi).min(0).values).mean()
        else:
            q = (1 - w2) * post.global_critic(s, a_pi).min(0).values  # eqs. 10-11, after the critic step
            if dual:
                q = q + w2 * post.local_critic(s, a_pi).min(0).values  # eq. 9
            want_actor = (alpha * log_pi - q).mean()
    assert logged["train/global_critic_loss"] == pytest.approx(want_g.item(), rel=1e-5)
    assert logged["train/actor_loss"] == pytest.approx(want_actor.item(), rel=1e-5, abs=1e-6)
    if dual:
        assert logged["train/local_critic_loss"] == pytest.approx(want_i.item(), rel=1e-5)


def test_local_batch_per_agent_is_refused_where_it_would_mix_agents() -> None:
    """Unknown values, plain MAGAC (no local critic), encoders with graph layers and MASAC are refused."""
    with pytest.raises(ValueError, match="unknown local_batch 'independent'"):
        small_model(dual_critic=True, local_batch="independent")
    with pytest.raises(ValueError, match="needs dual_critic=True"):
        small_model(local_batch="per_agent")
    with pytest.raises(ValueError, match=r"GraphPolicy read the others' too \(n_graph_layers=3"):
        small_model(dual_critic=True, local_batch="per_agent")
    with pytest.raises(ValueError, match="those of MASACPolicy read the others'"):
        MASAC("MlpPolicy", make_vec_env("cover-3", seed=0), dual_critic=True, local_batch="per_agent")


@pytest.mark.parametrize("decay", [0.0, -0.5, 1.5])
def test_decay_outside_0_1_is_refused(decay: float) -> None:
    with pytest.raises(ValueError, match=r"decay must be in \(0, 1\]"):
        small_model(dual_critic=True, decay=decay)


@pytest.mark.parametrize("tau", [0.0, 1.0, -0.2])
def test_critic_expectile_outside_0_1_is_refused(tau: float) -> None:
    with pytest.raises(ValueError, match=r"critic_expectile must be in \(0, 1\)"):
        small_model(dual_critic=True, critic_expectile=tau)


def test_expectile_td_loss_is_the_squared_error_at_one_half_and_optimistic_above() -> None:
    """At 0.5 the loss is ``mse_loss`` bit for bit (the default runs unchanged); fitted to targets 0 and 10
    in equal parts, a constant Q settles at the tau-expectile, ``10 tau`` (0.5: the mean 5; 0.8: 8)."""
    q, y = th.randn(64, 3), th.randn(64, 3)
    assert th.equal(td_loss(q, y), th.nn.functional.mse_loss(q, y))
    targets = th.tensor([0.0, 10.0] * 32)
    for tau in (0.5, 0.8, 0.3):
        c = th.zeros(1, requires_grad=True)
        opt = th.optim.SGD([c], lr=0.05)
        for _ in range(500):
            opt.zero_grad()
            td_loss(c.expand(64), targets, tau).backward()
            opt.step()
        assert c.item() == pytest.approx(10 * tau, abs=1e-3)


def test_local_weight_follows_eq12_and_plain_magac_leaves_local_critic_alone() -> None:
    model = small_model(dual_critic=True, decay=0.97)
    model.learn(110)
    w2 = 1.0 * model.local_weight
    for _ in range(100):
        model.train(gradient_steps=1, batch_size=16)
        w2 *= 0.97
        assert model.local_weight == w2
        assert model.global_weight == 1.0 - w2
        assert model.logger.name_to_value["train/local_weight"] == w2
    assert w2 < 0.97 ** 100 * 1.000001

    late = small_model(dual_critic=True, decay=0.97, decay_start=30, learning_starts=60, buffer_size=1000)
    late.learn(60)  # the warm-up alone: no update yet
    for n in range(40):  # w2 stays 1 for the first 30 gradient steps, then decays by eq. 12
        late.train(gradient_steps=1, batch_size=16)
        assert late.local_weight == pytest.approx(0.97 ** max(0, n + 1 - 30), rel=1e-12)
    assert late.global_weight > 0.0
    with pytest.raises(ValueError, match="decay_start must be >= 0"):
        small_model(dual_critic=True, decay_start=-1)

    plain = small_model(dual_critic=False)
    before = [p.detach().clone() for p in plain.policy.local_critic.parameters()]
    plain.learn(400)
    assert plain._n_updates > 0 and plain.local_weight == 0.0
    for p, b in zip(plain.policy.local_critic.parameters(), before):
        assert p.grad is None and th.equal(p, b)


def test_an_unread_global_critic_can_be_skipped_and_the_rest_trains_bit_for_bit(tmp_path: Path) -> None:
    """MAGAC-DD with decay 1 and critics on the raw observations never reads Q_g: ``train_global_critic=False``
    leaves the actor, the local critic and their targets exactly as training it does, the global critic at
    its initialisation; it survives save/load, any reader of Q_g is named in the refusal, and training the
    unread critic gets a hint."""
    kwargs = {"dual_critic": True, "decay": 1.0, "policy_kwargs": {**SMALL, "n_graph_layers": 0,
                                                                   "encoder_mode": "separate",
                                                                   "critic_encoder": False}}
    with pytest.warns(UserWarning, match="trains a global critic that nothing reads"):
        full = small_model(**kwargs)  # each model seeds torch's global generator: one after the other
    init = copy.deepcopy(full.policy.global_critic.state_dict())
    full.learn(400)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # skipped: no hint
        skip = small_model(**kwargs, train_global_critic=False)
    skip.learn(400)
    assert skip._n_updates == full._n_updates > 50
    for part in ("actor", "actor_encoder", "local_critic", "local_critic_target"):
        a, b = getattr(full.policy, part).state_dict(), getattr(skip.policy, part).state_dict()
        assert all(th.equal(a[k], b[k]) for k in a), part
    trained = full.policy.global_critic.state_dict()
    assert not all(th.equal(trained[k], init[k]) for k in init)
    assert all(th.equal(v, init[k]) for k, v in skip.policy.global_critic.state_dict().items())
    assert "train/global_critic_loss" not in skip.logger.name_to_value
    skip.save(tmp_path / "skip.zip")
    assert MAGAC.load(tmp_path / "skip.zip").train_global_critic is False

    with pytest.raises(ValueError, match=r"decay=0.999 \(w2=1\) moves the actor over"):
        small_model(**{**kwargs, "decay": 0.999}, train_global_critic=False)
    with pytest.raises(ValueError, match="plain MAGAC learns through the global critic alone"):
        small_model(**{**kwargs, "dual_critic": False}, train_global_critic=False)
    with pytest.raises(ValueError, match="trains weights the local critic reads"):
        small_model(dual_critic=True, decay=1.0, train_global_critic=False)  # the critics' shared encoder
    skip.decay = 0.99  # changed after the constructor: refused before the update, not silently skipped
    with pytest.raises(ValueError, match="moves the actor over"):
        skip.train(gradient_steps=1, batch_size=8)


def test_per_critic_encoders_feed_each_twin_its_own_features() -> None:
    """share_critic_encoder=False: twin k (global and local) reads encoder k only; both are trained."""
    pk = dict(SMALL, share_critic_encoder=False, encoder_mode="separate")
    model = small_model(dual_critic=True, policy_kwargs=pk)
    p = model.policy
    assert len(p.encoder.encoders) == 2 and len(p.encoder_target.encoders) == 2
    obs = th.as_tensor(np.random.default_rng(0).normal(size=(4, 3, p.observation_space.shape[0])),
                       dtype=th.float32)
    a = th.zeros(4, 3, p.action_space.shape[0])
    s = p.critic_features(obs)
    assert s.shape == (2, 4, 3, p.encoder.features_dim)
    before = [c(s, a) for c in (p.global_critic, p.local_critic)]
    with th.no_grad():  # perturb encoder 1: only twin 1's values move
        for w in p.encoder.encoders[1].parameters():
            w.add_(0.5)
    after = [c(p.critic_features(obs), a) for c in (p.global_critic, p.local_critic)]
    for b, c in zip(before, after):
        assert th.equal(b[0], c[0]) and not th.allclose(b[1], c[1])
    start = [w.detach().clone() for w in p.encoder.parameters()]
    model.learn(200)
    assert all(not th.equal(w, w0) for w, w0 in zip(p.encoder.parameters(), start))
    with pytest.raises(ValueError, match="needs encoder_mode='separate'"):
        small_model(policy_kwargs=dict(SMALL, share_critic_encoder=False))


def test_critics_without_an_encoder_read_observation_and_action_in_their_first_layer() -> None:
    """critic_encoder=False: each critic's first layer sees [o_j, a_j] (SAC's critic); the encoder (and its
    graph) is the actor's alone; both are trained."""
    model = small_model(dual_critic=True, policy_kwargs=dict(SMALL, critic_encoder=False, encoder_mode="separate"))
    p = model.policy
    obs_dim, act_dim = p.observation_space.shape[0], p.action_space.shape[0]
    assert not list(p.encoder.parameters()) and p.actor.latent[0].in_features == p.actor_encoder.features_dim
    for critic in (p.global_critic, p.local_critic):
        first = critic.nets[0]["embed"][0] if critic is p.global_critic else critic.q_nets[0][0]
        assert first.in_features == obs_dim + act_dim
    obs = th.as_tensor(np.random.default_rng(0).normal(size=(4, 3, obs_dim)), dtype=th.float32)
    assert th.equal(p.critic_features(obs), obs)
    q = p.global_critic(p.critic_features(obs), th.zeros(4, 3, act_dim))
    with th.no_grad():  # the actor's encoder no longer shapes the critics' values
        for w in p.actor_encoder.parameters():
            w.add_(0.5)
    assert th.equal(q, p.global_critic(p.critic_features(obs), th.zeros(4, 3, act_dim)))
    with th.no_grad():
        for w in p.actor_encoder.parameters():
            w.sub_(0.5)
    start = [w.detach().clone() for m in (p.actor_encoder, p.global_critic, p.local_critic) for w in m.parameters()]
    model.learn(200)
    now = [w for m in (p.actor_encoder, p.global_critic, p.local_critic) for w in m.parameters()]
    assert all(not th.equal(w, w0) for w, w0 in zip(now, start))
    with pytest.raises(ValueError, match="critic_encoder=False needs encoder_mode='separate'"):
        small_model(policy_kwargs=dict(SMALL, critic_encoder=False))


def test_shared_critic_layer_is_one_layer_trained_by_both_critic_losses(tmp_path) -> None:
    """share_critic_layer: local critic k's first layer is global critic k's embedding of [o_j, a_j], held
    once by the critic optimizer, trained by the local loss (eq. 14) and the global one (eq. 16), and still
    shared after save/load; the targets keep one copy each."""
    pk = dict(SMALL, critic_encoder=False, encoder_mode="separate", share_critic_layer=True)
    model = small_model(dual_critic=True, decay=1.0, policy_kwargs=pk)
    p = model.policy
    obs_dim, act_dim = p.observation_space.shape[0], p.action_space.shape[0]
    for k in range(p.n_critics):
        assert p.local_critic.q_nets[k][0] is p.global_critic.nets[k]["embed"]
        assert p.local_critic_target.q_nets[k][0] is not p.global_critic_target.nets[k]["embed"]
    held = [q for group in p.critic_optimizer.param_groups for q in group["params"]]
    assert len(held) == len({id(q) for q in held})
    assert {id(q) for q in held} == {id(q) for m in (p.local_critic, p.global_critic) for q in m.parameters()}
    shared = p.global_critic.nets[0]["embed"][0].weight
    obs = th.as_tensor(np.random.default_rng(0).normal(size=(4, 3, obs_dim)), dtype=th.float32)
    a = th.as_tensor(np.random.default_rng(1).uniform(-1, 1, size=(4, 3, act_dim)), dtype=th.float32)
    for critic in (p.local_critic, p.global_critic):  # each loss alone reaches the shared layer
        p.critic_optimizer.zero_grad()
        critic(p.critic_features(obs), a)[0].pow(2).mean().backward()
        assert shared.grad is not None and shared.grad.abs().sum() > 0
    p.critic_optimizer.zero_grad()
    before = [c(obs, a).detach() for c in (p.local_critic, p.global_critic)]
    with th.no_grad():
        shared.add_(0.5)
    for b, c in zip(before, (p.local_critic, p.global_critic)):
        assert not th.allclose(b[0], c(obs, a)[0]) and th.equal(b[1], c(obs, a)[1])
    start = shared.detach().clone()
    model.learn(300)
    assert not th.equal(shared, start)
    model.save(tmp_path / "m.zip")
    loaded = MAGAC.load(tmp_path / "m.zip")
    lp = loaded.policy
    assert lp.share_critic_layer and lp.local_critic.q_nets[1][0] is lp.global_critic.nets[1]["embed"]
    assert th.equal(lp.local_critic.q_nets[0][0][0].weight, shared)
    with pytest.raises(ValueError, match="share_critic_layer=True needs a hidden layer"):
        small_model(policy_kwargs=dict(pk, net_arch=[]))
    with pytest.raises(ValueError, match="share_critic_layer=True needs the graph's global critic"):
        MASAC("MlpPolicy", make_vec_env("cover-3", n_envs=1, seed=0), policy_kwargs=pk, seed=0)


@pytest.mark.parametrize("pk, total", [
    ({}, -105.2857691461818),
    ({"n_graph_layers": 0, "encoder_mode": "separate", "critic_encoder": False, "net_arch": [128, 128]},
     50.19630869747027),
])
def test_seeded_initial_weights_are_those_of_the_recorded_runs(pk: dict, total: float) -> None:
    """A seeded model starts from the weights the recorded runs of docs/results.md started from (torch 2.13.0
    CPU, one thread as conftest sets): building the networks in another order changes them all (b0751a3
    moved the sum by 13, session 23). The tolerance passes float noise (torch's orthogonal init differs by
    about 1e-4 here between one and two threads), not a reordering. If a change means to, update these
    sums and say in docs/results.md which runs it affects."""
    model = MAGAC("GraphPolicy", make_vec_env("cover-3", n_envs=1, seed=0), seed=0, dual_critic=True,
                  policy_kwargs=pk)
    got = sum(float(v.double().sum()) for v in model.policy.state_dict().values())
    assert got == pytest.approx(total, rel=0, abs=1e-2)


def test_save_load_in_fresh_process(tmp_path) -> None:
    model = small_model(dual_critic=True)
    model.learn(300)
    obs = make_vec_env("cover-3", n_envs=2, seed=5).reset()
    np.save(tmp_path / "obs.npy", obs)
    np.save(tmp_path / "act.npy", model.predict(obs, deterministic=True)[0])
    th.save({k: v.clone() for k, v in model.policy.state_dict().items()}, tmp_path / "params.pt")
    model.save(tmp_path / "model.zip")
    # the fresh process computes with this one's torch threads (tests/conftest.py: 1), or sums over the
    # hidden units may round differently (6e-8 on two threads) and the exact action check would fail
    script = f"""
import numpy as np, torch as th
th.set_num_threads({th.get_num_threads()})
from sb3_magac import MAGAC
from sb3_magac.wrappers import make_vec_env
m = MAGAC.load(r"{tmp_path / 'model.zip'}", env=make_vec_env("cover-3", n_envs=2))
want = th.load(r"{tmp_path / 'params.pt'}")
got = m.policy.state_dict()
assert set(got) == set(want) and all(th.equal(got[k], want[k]) for k in want), "parameters differ"
act = m.predict(np.load(r"{tmp_path / 'obs.npy'}"), deterministic=True)[0]
assert np.array_equal(act, np.load(r"{tmp_path / 'act.npy'}")), "actions differ"
assert m.dual_critic and m.local_weight < 1.0
print("ok")
"""
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and "ok" in out.stdout, out.stderr


def test_seed_gives_reproducible_runs() -> None:
    params = []
    for _ in range(2):
        model = small_model(dual_critic=True)
        model.learn(300)
        params.append(th.nn.utils.parameters_to_vector(model.policy.parameters()).detach())
    assert th.equal(params[0], params[1])


@pytest.mark.parametrize("steps", [25, 24, 1])
def test_colored_noise_is_unit_gaussian_and_correlated_by_beta(steps: int) -> None:
    """Each sequence is about unit variance; steps are independent at beta 0 and ever more correlated at
    1 (pink) and 2 (red), which is what carries an agent on a detour for several steps."""
    rng = np.random.default_rng(0)
    lag1 = []
    for beta in (0.0, 1.0, 2.0):
        x = colored_noise(beta, steps, (4000, 2), rng)
        assert x.shape == (4000, 2, steps)
        assert abs(x.mean()) < 0.05 and 0.9 < x.std() < 1.2
        if steps > 1:
            lag1.append(float(np.mean(x[..., 1:] * x[..., :-1]) / np.mean(x * x)))
    if steps > 1:
        assert abs(lag1[0]) < 0.03 and 0.4 < lag1[1] < lag1[2]


def test_noise_beta_drives_the_rollout_actions_and_restarts_each_episode() -> None:
    """With ``noise_beta > 0`` each stored action is ``tanh(mean + std * eps)`` for the slot's next noise step
    (here eps = 0: the deterministic action), and a slot starts a new sequence when its episode ends."""
    model = small_model(dual_critic=True, noise_beta=1.0, noise_steps=25, learning_starts=30, buffer_size=1000)
    model.learn(90)  # past the warm-up: the colored noise drives the next steps
    assert model._noise is not None and model._noise.buffer.shape == (3, model.action_space.shape[0], 25)
    model._noise.sample = lambda: np.zeros_like(model._noise.buffer[:, :, 0])  # type: ignore[method-assign]
    steps = model.replay_buffer.pos
    want = model.policy.scale_action(model.predict(model._last_obs, deterministic=True)[0])  # before the update
    model.learn(3, reset_num_timesteps=False)  # one vector step: 3 slots
    stored = model.replay_buffer.actions[steps, 0]  # (N, A), scaled to [-1, 1]
    np.testing.assert_allclose(stored, want, atol=1e-6)
    with pytest.raises(ValueError, match="noise_beta must be >= 0"):
        small_model(noise_beta=-1.0)
    model = small_model(dual_critic=True, noise_beta=2.0, noise_steps=40, learning_starts=30)  # 40: not 25
    model.learn(3 * 25 * 4)  # four whole episodes: every slot ended one just now (90 noise steps drawn)
    assert (model._noise.t == model._noise.steps).all()
    model.learn(3 * 5, reset_num_timesteps=False)
    assert (model._noise.t == 5).all()


def test_state_noise_is_unit_gaussian_a_function_of_the_state_and_shared_by_a_group() -> None:
    """``StateNoise``: each entry is about a unit Gaussian over matrices; within a sequence the same features
    give the same noise (a perturbed policy, not a fresh draw); the slots of a group share the matrix (equal
    features, equal noise) where other groups and ``group_size = 1`` do not; the shared mean of the features
    is left out; a reset redraws the group's matrix."""
    rng = np.random.default_rng(0)
    z = rng.standard_normal((4, 16)) + 5.0  # two groups of two slots; a large shared part, as after a ReLU
    z[1] = z[0]
    draws = []
    for _ in range(2000):
        noise = StateNoise(4, 2, 16, 3, steps=25, seed=int(rng.integers(1 << 30)))
        noise.mean = np.full(16, 5.0)
        draws.append(noise.sample(z))
    eps = np.stack(draws)  # (draws, slots, action)
    assert abs(eps.mean()) < 0.05 and 0.95 < eps.std() < 1.05
    np.testing.assert_allclose(eps[:, 0], eps[:, 1])  # one group, equal features: equal noise
    assert abs(np.corrcoef(eps[:, 0, 0], eps[:, 2, 0])[0, 1]) < 0.1  # other group: its own matrix
    noise = StateNoise(4, 1, 16, 3, steps=25, seed=1)
    first = noise.sample(z)
    assert not np.allclose(first[0], first[1])  # group_size 1: each slot its own matrix
    np.testing.assert_allclose(noise.sample(z), first)  # same state, same sequence: same noise
    noise.reset(np.array([False, False, True, False]))
    again = noise.sample(z)
    np.testing.assert_allclose(again[:2], first[:2])
    assert not np.allclose(again[2], first[2])  # the reset slot's matrix is new
    flat = StateNoise(2, 1, 16, 3, steps=25, seed=2)
    assert np.allclose(flat.sample(np.full((2, 16), 7.0)), 0.0)  # features all shared: nothing left to perturb
    with pytest.raises(ValueError, match="whole number of groups"):
        StateNoise(5, 2, 16, 3, steps=25)
    rel = StateNoise(4, 2, 16, 3, steps=25, seed=3, centre="group")
    pair = rng.standard_normal((4, 16))
    eps = rel.sample(pair)  # in a group of two the centred features are opposite: so are the deviations
    np.testing.assert_allclose(eps[0], -eps[1])
    np.testing.assert_allclose(eps[2], -eps[3])
    assert not np.allclose(np.abs(eps[0]), np.abs(eps[2]))  # each group its own matrix
    np.testing.assert_allclose(rel.sample(pair + 3.0), eps)  # what the whole group shares does not count
    with pytest.raises(ValueError, match="centre must be"):
        StateNoise(4, 1, 16, 3, steps=25, centre="group")


@pytest.mark.parametrize("mode", ["agent", "copy", "relative"])
def test_noise_state_drives_the_rollout_actions(mode: str) -> None:
    """With ``noise_state`` each stored action is ``tanh(mean + std * eps)``, ``eps`` the state noise of the
    actor's last hidden layer for the slot's group (one per agent, or one per env copy of N agents)."""
    model = small_model(dual_critic=True, noise_state=mode, learning_starts=30, buffer_size=1000)
    model.learn(90)
    noise = model._noise
    assert isinstance(noise, StateNoise) and noise.group_size == (1 if mode == "agent" else 3)
    assert noise.centre == ("group" if mode == "relative" else "running")
    obs = model.policy.obs_to_tensor(model._last_obs)[0]
    with th.no_grad():
        z, mean, log_std = model.policy.action_latent(obs)
    state = copy.deepcopy((noise.rng.bit_generator.state, noise.weights, noise.t, noise.mean))
    eps = noise.sample(z.numpy())
    noise.rng.bit_generator.state, noise.weights, noise.t, noise.mean = state  # the rollout draws it again
    want = th.tanh(mean + log_std.exp() * th.as_tensor(eps, dtype=mean.dtype)).numpy()
    steps = model.replay_buffer.pos
    model.learn(3, reset_num_timesteps=False)  # one vector step: 3 slots
    np.testing.assert_allclose(model.replay_buffer.actions[steps, 0], want, atol=1e-6)
    with pytest.raises(ValueError, match="unknown noise_state"):
        small_model(noise_state="joint")
    with pytest.raises(ValueError, match="two kinds of exploration noise"):
        small_model(noise_state=mode, noise_beta=1.0)
    if mode == "relative":  # one agent a copy has no teammates to centre on
        with pytest.raises(ValueError, match="at least two agents a copy"):
            MAGAC("GraphPolicy", make_vec_env("cover-1", n_envs=1), noise_state=mode)
