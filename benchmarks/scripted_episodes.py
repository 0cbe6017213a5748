"""The episode loop that formation_scripted.py and tag_scripted.py share: a scripted controller on the
benchmark's own score."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from sb3_magac.wrappers import make_parallel_env
from sb3_magac.wrappers.scripted import planar_action

Forces = Callable[[Any], Mapping[str, np.ndarray]]  # mpe2 world -> a 2-D force for each learning agent by name


def scripted_scores(env_id: str, episodes: int, forces: Forces, seed: int = 0) -> np.ndarray:
    """The score of each of ``episodes`` episodes (env seeds ``seed``, ``seed + 1``, ...) when every learning
    agent takes ``planar_action`` of its force: the wrapped env's ``score`` summed over the agents and steps,
    as every table here reports it."""
    env = make_parallel_env(env_id)
    world = env.unwrapped.world
    scores = np.zeros(episodes)
    for ep in range(episodes):
        env.reset(seed=seed + ep)
        while env.agents:
            by_name = forces(world)
            _, _, _, _, infos = env.step({name: planar_action(by_name[name]) for name in env.agents})
            scores[ep] += sum(info["score"] for info in infos.values())
    return scores
