"""MASAC, the "no graph" ablation: MAGAC's update on MLPs over concatenations (issue 5)."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from helpers import assert_learns

from sb3_magac import MAGAC
from sb3_magac.masac import MASAC
from sb3_magac.masac.policies import own_first
from sb3_magac.wrappers import make_vec_env

SMALL = {"hidden_dim": 32, "net_arch": [32, 32]}


def test_own_first_rotates_the_agents() -> None:
    x = th.arange(3).reshape(1, 3, 1).float()
    assert own_first(x)[0].tolist() == [[0, 1, 2], [1, 2, 0], [2, 0, 1]]


@pytest.mark.parametrize("n", [3, 5])
def test_inputs_grow_with_n(n: int) -> None:
    env = make_vec_env(f"cover-{n}")
    model = MASAC("MlpPolicy", env, policy_kwargs=SMALL, seed=0)
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    first = next(m for m in model.policy.encoder.modules() if isinstance(m, th.nn.Linear))
    assert first.in_features == n * obs_dim
    critic_first = next(m for m in model.policy.global_critic.modules() if isinstance(m, th.nn.Linear))
    assert critic_first.in_features == 32 + n * act_dim
    graph = MAGAC("GraphPolicy", env, policy_kwargs=SMALL, seed=0)
    assert sum(p.numel() for p in model.policy.parameters()) != sum(p.numel() for p in graph.policy.parameters())


def test_critics_without_an_encoder_read_every_observation_and_action() -> None:
    """critic_encoder=False: MASAC's global critic's first layer reads [o_i, o_others, a_i, a_others], its
    local critic's [o_i, o_others, a_i]; the concatenation encoder is the actor's alone."""
    env = make_vec_env("cover-3")
    model = MASAC("MlpPolicy", env, policy_kwargs=dict(SMALL, encoder_mode="separate", critic_encoder=False), seed=0)
    p, n = model.policy, 3
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    assert p.global_critic.q_nets[0][0].in_features == n * (obs_dim + act_dim)
    assert p.local_critic.q_nets[0][0].in_features == n * obs_dim + act_dim
    obs = th.as_tensor(np.random.default_rng(0).normal(size=(2, n, obs_dim)), dtype=th.float32)
    assert th.equal(p.critic_features(obs), own_first(obs))
    assert p.actor.latent[0].in_features == p.actor_encoder.features_dim == 32


def test_save_load_round_trip_and_fixed_n(tmp_path) -> None:
    env = make_vec_env("cover-3", n_envs=2, seed=0)
    model = MASAC("MlpPolicy", env, policy_kwargs=SMALL, learning_starts=100, seed=0)
    model.learn(600)
    model.save(tmp_path / "m.zip")
    loaded = MASAC.load(tmp_path / "m.zip", env=env)
    obs = env.reset()
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0])
    assert loaded.num_timesteps == model.num_timesteps == 600
    po = {"num_agent_neighbors": 2, "num_landmark_neighbors": 3}
    fixed = MASAC("MlpPolicy", make_vec_env("cover-3", **po), policy_kwargs=SMALL)
    with pytest.raises(ValueError, match="sized for 3 agents"):
        fixed.set_env(make_vec_env("cover-5", **po))


def test_masac_learns_cover3() -> None:
    """A short run beats random by a margin a broken update cannot reach (lr 0: measured in the note).
    After 7k env steps seeds 0 / 1 / 2 score -126.3 / -128.3 / -128.4 against random -152.4 on the same
    100 episodes (margins 26.1 / 24.1 / 24.0; seed 0 after 10k, the budget until session 35: -125.5)."""
    env = make_vec_env("cover-3", n_envs=2, seed=0)
    model = MASAC("MlpPolicy", env, seed=0, gamma=0.95, global_reward="reward", learning_starts=500,
                  policy_kwargs={"hidden_dim": 64, "net_arch": [64, 64]})
    assert_learns(model, 7_000, margin=20)
