"""MADDPG: centralized critics on N * (obs + act) inputs, the per-agent update, N-tied models, save/load, learning."""

from __future__ import annotations

import copy
import typing
from functools import partial

import numpy as np
import pytest
import torch as th
from helpers import PO, assert_learns, fixed_batch, seeded_model
from stable_baselines3.common import type_aliases
from stable_baselines3.common.vec_env import VecEnv

from sb3_magac.experiment import score
from sb3_magac.maddpg import MADDPG, MADDPGPolicy
from sb3_magac.maddpg.policies import AgentLinear, clip_grad_norm_per_net
from sb3_magac.wrappers import make_vec_env

SMALL = {"net_arch": [32, 32]}
small_model = partial(seeded_model, MADDPG, "MlpPolicy", SMALL, n_envs=1, learning_starts=100)


def first_linear(module: th.nn.Module) -> AgentLinear:
    return next(m for m in module.modules() if isinstance(m, AgentLinear))


@pytest.mark.parametrize("share", [False, True])
@pytest.mark.parametrize("env_id", ["cover-3", "cover-4"])
def test_critic_input_is_all_observations_and_actions(env_id: str, share: bool) -> None:
    model = small_model(env_id, n_envs=2, share_parameters=share)
    n, d, a = model.num_agents, model.observation_space.shape[0], model.action_space.shape[0]
    assert (n, d, a) == ({"cover-3": 3, "cover-4": 4}[env_id], 6 * n, 5)
    n_nets = 1 if share else n
    critic, actor = first_linear(model.policy.critic), first_linear(model.policy.actor)
    assert critic.in_features == n * (d + a) and critic.weight.shape == (n_nets, n * (d + a), 32)
    assert actor.in_features == d and actor.weight.shape == (n_nets, d, 32)  # the actors stay decentralized
    assert first_linear(model.policy.critic_target).weight.shape == critic.weight.shape
    obs = th.randn(7, n, d)
    assert model.policy.critic(obs, th.rand(7, n, a) * 2 - 1).shape == (7, n)  # one Q per agent


def test_one_critic_and_one_actor_per_agent() -> None:
    """Separate networks: changing agent 1's weights changes only agent 1's Q and action."""
    policy = small_model().policy
    obs, act = th.randn(5, 3, 18), th.rand(5, 3, 5) * 2 - 1
    with th.no_grad():
        q, mu = policy.critic(obs, act), policy.actor(obs)
        for m in (policy.critic, policy.actor):
            first_linear(m).weight[1] += 1.0
        q2, mu2 = policy.critic(obs, act), policy.actor(obs)
    assert th.equal(q[:, [0, 2]], q2[:, [0, 2]]) and not th.allclose(q[:, 1], q2[:, 1])
    assert th.equal(mu[:, [0, 2]], mu2[:, [0, 2]]) and not th.allclose(mu[:, 1], mu2[:, 1])
    assert th.all(mu.abs() <= 1)  # tanh output, rescaled by SB3 to the env's [0, 1]


def reference_mlp(layers: th.nn.Sequential, k: int, x: th.Tensor) -> th.Tensor:
    """Network k of a stack, layer by layer with plain matrix products (k = 0 when shared)."""
    for m in layers:
        x = x @ m.weight[k] + m.bias[k, 0] if isinstance(m, AgentLinear) else m(x)
    return x


@pytest.mark.parametrize("share", [False, True])
def test_train_is_maddpg_agent_by_agent(share: bool) -> None:
    """Critic i: (Q_i(x, a) - r_i - gamma (1 - d) Q'_i(x', mu'(o')))^2; actor i: -Q_i(x, a_1..mu_i(o_i)..a_N)."""
    model = small_model(share_parameters=share, gamma=0.9)
    model.learn(110)  # sets up the logger
    data = fixed_batch(model)
    model.replay_buffer.sample = lambda *a, **k: data  # type: ignore[method-assign]
    pre = copy.deepcopy(model.policy)
    model.train(gradient_steps=1, batch_size=8)
    logged, post, n = model.logger.name_to_value, model.policy, 3
    o, a, o2 = data.observations, data.actions, data.next_observations

    def joint(i: int, obs: th.Tensor, act: th.Tensor) -> th.Tensor:  # agent i's view: i, i+1, ..., i-1
        order = [(i + k) % n for k in range(n)]
        return th.cat([obs[:, order].flatten(1), act[:, order].flatten(1)], dim=1)

    with th.no_grad():
        critic_losses, actor_losses = [], []
        mu_next = th.stack([th.tanh(reference_mlp(pre.actor_target.mu, 0 if share else j, o2[:, j]))
                            for j in range(n)], dim=1)
        for i in range(n):
            k = 0 if share else i
            y = data.rewards[:, i] + 0.9 * (1 - data.dones[:, 0]) * reference_mlp(
                pre.critic_target.q_net, k, joint(i, o2, mu_next))[:, 0]
            q = reference_mlp(pre.critic.q_net, k, joint(i, o, a))[:, 0]
            critic_losses.append(((q - y) ** 2).mean())
            a_i = a.clone()
            a_i[:, i] = th.tanh(reference_mlp(pre.actor.mu, k, o[:, i]))
            actor_losses.append(-reference_mlp(post.critic.q_net, k, joint(i, o, a_i)).mean())
    assert logged["train/critic_loss"] == pytest.approx(th.stack(critic_losses).mean().item(), rel=1e-5)
    assert logged["train/actor_loss"] == pytest.approx(th.stack(actor_losses).mean().item(), rel=1e-5)
    for net, target in ((post.critic, post.critic_target), (post.actor, post.actor_target)):
        moved = [(t - p).abs().max().item() for t, p in zip(target.parameters(), net.parameters())]
        assert max(moved) > 0  # polyak: targets follow slowly (tau = 0.01)


def test_gradient_clipping_is_per_agent() -> None:
    layer = AgentLinear(3, 4, 2)
    (layer(th.randn(6, 3, 4)) * th.tensor([1.0, 10.0, 1e-3]).view(1, 3, 1)).sum().backward()
    want = []
    for k in range(3):
        w, b = layer.weight.grad[k].clone(), layer.bias.grad[k].clone()
        norm = th.cat([w.flatten(), b.flatten()]).norm()
        want.append(min(1.0, 0.5 / (norm.item() + 1e-6)) * th.cat([w.flatten(), b.flatten()]))
    clip_grad_norm_per_net(layer.parameters(), 0.5)
    for k in range(3):
        got = th.cat([layer.weight.grad[k].flatten(), layer.bias.grad[k].flatten()])
        assert th.allclose(got, want[k], rtol=1e-5, atol=1e-8)
    assert layer.weight.grad[2].norm() < 0.1  # a small gradient is left alone


def test_exploration_noise_is_gaussian_in_the_scaled_space() -> None:
    model = small_model(n_envs=4, action_noise_std=0.1)
    model.learn(200)
    det, _ = model.predict(model._last_obs, deterministic=True)
    assert np.array_equal(det, model.predict(model._last_obs, deterministic=False)[0])  # a deterministic actor
    actions, buffer_actions = model._sample_action(model.learning_starts, None, model.n_envs)
    assert actions.shape == buffer_actions.shape == (12, 5)
    np.testing.assert_allclose(actions, model.policy.unscale_action(buffer_actions), atol=1e-6)
    noise = buffer_actions - model.policy.scale_action(det)
    inside = np.abs(buffer_actions) < 1  # away from the clip
    assert 0.05 < noise[inside].std() < 0.15 and np.abs(noise).max() > 0
    model.action_noise_std = 0.0
    np.testing.assert_allclose(model._sample_action(model.learning_starts, None, model.n_envs)[0], det, atol=1e-6)


def test_a_model_with_separate_networks_is_tied_to_its_n(tmp_path) -> None:
    model = small_model(env_kwargs=PO)
    model.save(tmp_path / "m3.zip")
    four = make_vec_env("cover-4", n_envs=1, seed=0, **PO)
    assert four.observation_space.shape == model.observation_space.shape
    with pytest.raises(ValueError, match="separate networks for 3 agents"):
        model.set_env(four)
    with pytest.raises(ValueError, match="separate networks for 3 agents"):
        MADDPG.load(tmp_path / "m3.zip", env=four)
    with pytest.raises(ValueError, match="separate networks for 3 agents"):
        score(model, "cover-4", 2, **PO)

    shared = small_model(env_kwargs=PO, share_parameters=True)
    assert shared.policy_kwargs["share_parameters"] and shared.policy.share_parameters
    with pytest.warns(UserWarning, match="empty one"):
        shared.set_env(four)  # a shared actor acts for any N, the N-sized critic cannot train there
    assert shared.predict(four.reset(), deterministic=True)[0].shape == (4, 5)
    with pytest.raises(ValueError, match="built for 3 agents"):
        shared.learn(300)


def test_save_load_round_trip(tmp_path) -> None:
    model = small_model(n_envs=2)
    model.learn(600)
    assert model._n_updates > 0
    obs = make_vec_env("cover-3", n_envs=3, seed=5).reset()
    act = model.predict(obs, deterministic=True)[0]
    model.save(tmp_path / "maddpg.zip")
    loaded = MADDPG.load(tmp_path / "maddpg.zip", env=make_vec_env("cover-3", n_envs=2, seed=1))
    assert isinstance(loaded.policy, MADDPGPolicy) and not loaded.share_parameters
    assert loaded.num_timesteps == model.num_timesteps == 600 and loaded._n_updates == model._n_updates
    want, got = model.policy.state_dict(), loaded.policy.state_dict()
    assert set(got) == set(want) and all(th.equal(got[k], want[k]) for k in want)
    assert np.array_equal(loaded.predict(obs, deterministic=True)[0], act)
    opt = loaded.policy.critic_optimizer.state_dict()["state"]
    assert opt and int(opt[0]["step"]) == model._n_updates  # Adam's moments came back too
    loaded.learn(120, reset_num_timesteps=False)
    assert loaded.num_timesteps == 720


def test_constructor_annotations_resolve() -> None:
    hints = typing.get_type_hints(MADDPG.__init__, localns={**vars(type_aliases), "VecEnv": VecEnv})
    assert {"share_parameters", "action_noise_std", "tau", "policy_kwargs"} <= set(hints)
    assert MADDPG.policy_aliases == {"MADDPGPolicy": MADDPGPolicy, "MlpPolicy": MADDPGPolicy}
    with pytest.raises(ValueError, match="share_parameters"):
        small_model(share_parameters=True, policy_kwargs={**SMALL, "share_parameters": False})


# The fastest-learning setting measured on cover-3: 8 copies (one update per 8 env steps), batch 256, tau 0.05,
# gamma 0.95, [64, 64]. Measured: -112.6 / -113.3 (seeds 0 / 1) after 32k env steps vs random -152.4 on the
# same evaluation episodes, about 40 s of CPU. A broken update stays at the floor: learning_rate=0 or a frozen
# actor -150.3, a critic that never trains -246.6 (margins +2.1, +2.1, -94.2).
FAST = {"gamma": 0.95, "batch_size": 256, "tau": 0.05, "policy_kwargs": {"net_arch": [64, 64]}}
N_ENVS, ENV_STEPS = 8, 32_000


def test_maddpg_learns_cover3() -> None:
    env = make_vec_env("cover-3", n_envs=N_ENVS, seed=0)
    assert_learns(MADDPG("MlpPolicy", env, seed=0, **FAST), ENV_STEPS, margin=25)
