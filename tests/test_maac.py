"""MAAC: the attention critic's masking and equations, N-independence, save/load, and a short learning run."""

from __future__ import annotations

import math
from functools import partial

import numpy as np
import pytest
import torch as th
from helpers import PO, assert_learns, seeded_model

from sb3_magac.maac import MAAC, MAACPolicy
from sb3_magac.wrappers import make_vec_env

SMALL = {"hidden_dim": 32, "n_heads": 4, "net_arch": [32]}
small_model = partial(seeded_model, MAAC, "MAACPolicy", SMALL, n_envs=2, learning_starts=60)


def joint_batch(model: MAAC, batch: int = 6) -> tuple[th.Tensor, th.Tensor]:
    """Real observations (scaled up so the attention is far from uniform) and random actions in [-1, 1]."""
    obs = th.as_tensor(model.env.reset()).reshape(-1, model.num_agents, model.observation_space.shape[0])
    obs = obs.repeat(batch // obs.shape[0] + 1, 1, 1)[:batch] * 5
    g = th.Generator().manual_seed(0)
    return obs, th.rand(batch, model.num_agents, 5, generator=g) * 2 - 1


@pytest.mark.parametrize(("env_id", "env_kwargs"), [("cover-3", {}), ("cover-5", {}),
                                                    ("tag-3v1", {"prey": "learn"})])  # tag: two agent classes
def test_attention_weights_cover_the_other_agents(env_id: str, env_kwargs: dict) -> None:
    model = small_model(env_id, env_kwargs=env_kwargs)
    obs, actions = joint_batch(model)
    n = model.num_agents
    with th.no_grad():
        w = model.policy.critic.attention_weights(obs, actions)
    assert w.shape == (4, 6, n, n)
    assert th.all(w.diagonal(dim1=-2, dim2=-1) == 0)  # an agent never attends to itself
    assert th.allclose(w.sum(-1), th.ones(4, 6, n), atol=1e-6)  # a distribution over the others
    assert th.all(w >= 0) and w.max() > 1.5 / (n - 1)  # and not uniform


def test_attention_matches_a_per_agent_loop() -> None:
    """Batched, masked attention == the paper's per-agent softmax over j != i, head by head."""
    model = small_model("cover-4", policy_kwargs={**SMALL, "n_critics": 1})
    obs, actions = joint_batch(model)
    q_net = model.policy.critic.q_nets[0]
    n, h, d = model.num_agents, q_net.n_heads, q_net.head_dim
    with th.no_grad():
        e, x, w, _ = q_net.attend(obs, actions)
        s = q_net.s_encoder(obs)
        q_all, k_all, v_all = q_net.query(s), q_net.key(e), q_net.value(e)
        for i in range(n):
            others = [j for j in range(n) if j != i]
            for head in range(h):
                cols = slice(head * d, (head + 1) * d)
                logits = th.stack([(q_all[:, i, cols] * k_all[:, j, cols]).sum(-1) for j in others], -1)
                alpha = th.softmax(logits / math.sqrt(d), dim=-1)  # (B, N - 1)
                want = (alpha.unsqueeze(-1) * v_all[:, others, cols]).sum(1)
                assert th.allclose(x[:, i, cols], want, atol=1e-5)
                assert th.allclose(w[head, :, i, others], alpha, atol=1e-6)
        q = model.policy.critic(obs, actions)[0]
        assert th.allclose(q, q_net.head(th.cat([e, x], -1)).squeeze(-1), atol=1e-6)  # Q_i = f(e_i, x_i)


def test_critic_is_permutation_equivariant_and_the_actor_gradient_is_per_agent() -> None:
    model = small_model("cover-3")
    obs, actions = joint_batch(model)
    perm = th.tensor([2, 0, 1])
    critic = model.policy.critic
    with th.no_grad():
        q = critic(obs, actions)
        q_p = critic(obs[:, perm], actions[:, perm])
    assert q.shape == (2, 6, 3)
    assert th.allclose(q_p, q[:, :, perm], atol=1e-5)
    # Q_0 depends on a_1 through the attention, but the actor's Q_0 sees a_1 detached
    a = actions.clone().requires_grad_(True)
    critic(obs, a)[0, :, 0].sum().backward()
    assert a.grad[:, 1].abs().sum() > 0
    a.grad = None
    critic(obs, a, detach_others=True)[0, :, 0].sum().backward()
    assert a.grad[:, 1:].abs().sum() == 0 and a.grad[:, 0].abs().sum() > 0


def test_parameters_do_not_depend_on_n_and_transfer() -> None:
    counts = [sum(p.numel() for p in small_model(f"cover-{n}", env_kwargs=PO).policy.parameters()) for n in (3, 8)]
    assert counts[0] == counts[1]
    model = small_model("cover-3", env_kwargs=PO)
    model.learn(300)
    assert model._n_updates > 0
    for key in ("train/actor_loss", "train/critic_loss", "train/attention_penalty", "train/ent_coef"):
        assert key in model.logger.name_to_value
    big = make_vec_env("cover-6", n_envs=2, seed=1, **PO)
    with pytest.warns(UserWarning, match="empty one"):
        model.set_env(big)
    actions, _ = model.predict(big.reset(), deterministic=True)
    assert actions.shape == (12, 5)
    model.learn(60, reset_num_timesteps=False)  # and it keeps training at N = 6


def test_save_load_round_trip(tmp_path) -> None:
    model = small_model(ent_coef="auto_0.5")
    assert MAAC.policy_aliases["MlpPolicy"] is MAACPolicy
    model.learn(300)
    env = make_vec_env("cover-3", n_envs=3, seed=5)
    obs = env.reset()
    actions, state = model.predict(obs, deterministic=True)
    assert actions.shape == (9, 5) and state is None
    assert np.all((actions >= 0) & (actions <= 1))  # unscaled to mpe2's Box(0, 1)
    model.save(tmp_path / "maac.zip")
    loaded = MAAC.load(tmp_path / "maac.zip", env=env)
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], actions)
    want, got = model.policy.state_dict(), loaded.policy.state_dict()
    assert set(got) == set(want) and all(th.equal(got[k], want[k]) for k in want)
    assert th.equal(loaded.log_ent_coef, model.log_ent_coef)
    assert loaded.policy.n_heads == 4 and loaded.policy.hidden_dim == 32 and loaded.policy.n_critics == 2
    loaded.learn(60)  # and it trains after loading


# Measured (one thread, the same 100 evaluation episodes, random -152.4): after 8k env steps seeds 0 / 1 / 2
# score -112.9 / -125.4 / -121.2 (margins 39.5 / 27.0 / 31.3, session 35); after 12k (the budget until
# session 35) -104.7 / -108.8 / -104.7; with learning_rate=0 the run scores -150.4. The margin asked is 25.
# About 70 s of CPU beside another process (4 copies: one update of 128 joint samples per 4 env steps).
FAST = {"learning_rate": 3e-3, "gamma": 0.95, "tau": 0.01, "batch_size": 128,
        "policy_kwargs": {"hidden_dim": 64, "n_heads": 4, "net_arch": [64]}}
ENV_STEPS = 8_000


def test_maac_learns_cover3() -> None:
    env = make_vec_env("cover-3", n_envs=4, seed=0)
    assert_learns(MAAC("MAACPolicy", env, seed=0, **FAST), ENV_STEPS, margin=25)
