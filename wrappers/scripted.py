"""Non-learning agents: the prey of the tag scenarios, and the wrapper that hides them from the learners.

``ScriptedAgents`` acts for some agents of a ParallelEnv on every step, so only the learning agents
occupy VecEnv slots. Two prey policies ship: ``RandomPolicy`` (uniform actions, the default: it
matches the scale of the paper's Predator-prey numbers) and ``FleePolicy`` (run from the nearest
predator, keep off the walls).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo.utils.env import ParallelEnv
from pettingzoo.utils.wrappers import BaseParallelWrapper


def planar_action(force: np.ndarray) -> np.ndarray:
    """mpe2's continuous action ``[no_action, left, right, down, up]`` for a 2-D force ``(fx, fy)``:
    left / right carry its -x / +x part, down / up its -y / +y part (mpe2 moves by right - left, up - down)."""
    fx, fy = float(force[0]), float(force[1])
    return np.array([0.0, max(-fx, 0.0), max(fx, 0.0), max(-fy, 0.0), max(fy, 0.0)], dtype=np.float32)


class ScriptedPolicy:
    """A policy for one non-learning agent: ``act(agent, observation, env) -> action``."""

    def __init__(self, action_space: spaces.Space) -> None:
        self.action_space = action_space
        self.rng = np.random.default_rng()

    def reset(self, seed: int | None) -> None:
        """Reseed at a seeded env reset, so the same seed gives the same episodes."""
        if seed is not None:
            self.rng = np.random.default_rng(seed)

    def act(self, agent: str, observation: np.ndarray, env: ParallelEnv) -> np.ndarray:
        raise NotImplementedError


class RandomPolicy(ScriptedPolicy):
    """Uniformly random actions in the agent's Box (or Discrete) action space."""

    def act(self, agent: str, observation: np.ndarray, env: ParallelEnv) -> Any:
        space = self.action_space
        if isinstance(space, spaces.Box):
            return self.rng.uniform(space.low, space.high).astype(space.dtype)
        return int(self.rng.integers(space.n))


class FleePolicy(ScriptedPolicy):
    """Move away from the nearest predator (``adversary`` flag in mpe2), pulled back from the walls.

    Needs continuous mpe2 actions ``[no_action, left, right, down, up]``.
    """

    def __init__(self, action_space: spaces.Space, wall: float = 0.8) -> None:
        super().__init__(action_space)
        if not isinstance(action_space, spaces.Box):
            raise ValueError("FleePolicy needs continuous actions (continuous_actions=True)")
        self.wall = wall

    def act(self, agent: str, observation: np.ndarray, env: ParallelEnv) -> np.ndarray:
        world = env.unwrapped.world
        me = next(a for a in world.agents if a.name == agent)
        hunters = [a.state.p_pos for a in world.agents if getattr(a, "adversary", False)]
        direction = np.zeros(2)
        if hunters:
            away = me.state.p_pos - min(hunters, key=lambda p: float(np.sum((p - me.state.p_pos) ** 2)))
            direction = away / (np.linalg.norm(away) + 1e-8)
        out = np.abs(me.state.p_pos) > self.wall
        direction[out] -= np.sign(me.state.p_pos[out])  # steer back inside
        return np.clip(planar_action(direction), self.action_space.low, self.action_space.high)


PREY_POLICIES: dict[str, type[ScriptedPolicy]] = {"random": RandomPolicy, "flee": FleePolicy}


class ScriptedAgents(BaseParallelWrapper):
    """Act for the agents in ``policies`` on every step; the learners see a ParallelEnv without them.

    :param env: the ParallelEnv.
    :param policies: agent name -> ``ScriptedPolicy``.
    """

    def __init__(self, env: ParallelEnv, policies: Mapping[str, ScriptedPolicy]) -> None:
        super().__init__(env)
        unknown = set(policies) - set(env.possible_agents)
        if unknown:
            raise ValueError(f"scripted agents {sorted(unknown)} are not in {env.possible_agents}")
        self.policies = dict(policies)
        self.possible_agents = [a for a in env.possible_agents if a not in self.policies]
        self._scripted_obs: dict[str, Any] = {}

    @property
    def agents(self) -> list[str]:
        return [a for a in self.env.agents if a not in self.policies]

    def _split(self, d: dict[str, Any]) -> dict[str, Any]:
        return {a: v for a, v in d.items() if a not in self.policies}

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        obs, infos = self.env.reset(seed=seed, options=options)
        for k, policy in enumerate(self.policies.values()):
            policy.reset(None if seed is None else seed * 7919 + 1 + k)
        self._scripted_obs = {a: obs[a] for a in self.policies if a in obs}
        return self._split(obs), self._split(infos)

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        joint = dict(actions)
        for a, policy in self.policies.items():
            if a in self.env.agents:
                joint[a] = policy.act(a, self._scripted_obs.get(a), self.env)
        obs, rew, term, trunc, infos = self.env.step(joint)
        self._scripted_obs = {a: obs[a] for a in self.policies if a in obs}
        return self._split(obs), self._split(rew), self._split(term), self._split(trunc), self._split(infos)

    def state(self) -> np.ndarray:
        return self.env.state()
