"""Shared by the test files (importable because pytest puts this folder on sys.path)."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th

from sb3_magac.common.buffers import MultiAgentReplayBufferSamples
from sb3_magac.experiment import RandomAgent, score
from sb3_magac.wrappers import make_vec_env

PO = {"num_agent_neighbors": 2, "num_landmark_neighbors": 3}  # fixed-size observations for any N


def seeded_model(cls: type, policy: str, small: dict, env_id: str = "cover-3", n_envs: int = 1,
                 learning_starts: int = 100, env_kwargs: dict | None = None, **kwargs: Any) -> Any:
    """``cls(policy, ...)`` seeded, on a seeded VecEnv of ``env_id`` (``env_kwargs`` for the env), with the test
    file's small networks (``small``) unless ``policy_kwargs`` is given."""
    kwargs.setdefault("policy_kwargs", dict(small))
    env = make_vec_env(env_id, n_envs=n_envs, seed=0, **(env_kwargs or {}))
    return cls(policy, env, seed=0, learning_starts=learning_starts, **kwargs)


def fixed_batch(model, batch: int = 8, seed: int = 1, per_agent: bool = False) -> MultiAgentReplayBufferSamples:
    """A seeded joint batch of the model's shapes, for updates compared against a reference; ``per_agent``:
    shaped as ``sample_per_agent``'s (a done flag per agent)."""
    g = th.Generator().manual_seed(seed)
    n, d = model.num_agents, model.observation_space.shape[0]
    return MultiAgentReplayBufferSamples(
        observations=th.randn(batch, n, d, generator=g), actions=th.rand(batch, n, 5, generator=g) * 2 - 1,
        next_observations=th.randn(batch, n, d, generator=g),
        dones=(th.rand(batch, n if per_agent else 1, generator=g) < 0.3).float(),
        rewards=th.randn(batch, n, generator=g),
        team_rewards=th.randn(batch, n, generator=g), individual_rewards=th.randn(batch, n, generator=g))


def assert_learns(model, env_steps: int, margin: float, episodes: int = 100, env_id: str = "cover-3") -> None:
    """Train ``env_steps`` env steps, then the deterministic score must beat a seeded random policy by
    ``margin`` on the same evaluation episodes."""
    model.learn(env_steps * model.num_agents)
    learned = score(model, env_id, episodes)
    random = score(RandomAgent(model.action_space, seed=0), env_id, episodes, deterministic=False)
    print(f"{type(model).__name__} on {env_id} after {env_steps} env steps: {learned.mean():.1f} "
          f"(random {random.mean():.1f})")
    assert np.mean(learned) >= np.mean(random) + margin, (learned.mean(), random.mean())
