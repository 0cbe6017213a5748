"""What formation_scripted.py and tag_scripted.py share: the episode loop of a scripted controller on the
benchmark's own score, and the Hungarian matching of agents to the slots of a turned ring."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment

from sb3_magac.wrappers import make_parallel_env
from sb3_magac.wrappers.scripted import planar_action

Forces = Callable[[Any], Mapping[str, np.ndarray]]  # mpe2 world -> a 2-D force for each learning agent by name


def matched_ring(pos: np.ndarray, center: np.ndarray, radius: float, turns: Sequence[float]) -> np.ndarray:
    """Each agent's slot ``(N, 2)`` on the ring of N evenly spaced slots of ``radius`` round ``center``: the
    Hungarian matching of the agents to the slots, the ring turned by whichever of ``turns`` (the first slot's
    angle) gives the least summed distance."""
    n = len(pos)
    best: tuple[float, np.ndarray] | None = None
    for turn in turns:
        angles = turn + 2 * np.pi * np.arange(n) / n
        slots = center + radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
        dist = np.linalg.norm(pos[:, None] - slots[None], axis=-1)
        rows, cols = linear_sum_assignment(dist)
        if best is None or dist[rows, cols].sum() < best[0]:
            best = (float(dist[rows, cols].sum()), slots[cols])
    assert best is not None, "turns is empty"
    return best[1]


def scripted_steps(env_id: str, episodes: int, forces: Forces, seed: int = 0,
                   env_kwargs: Mapping[str, Any] | None = None) -> Iterator[tuple[int, dict]]:
    """``(episode, infos)`` for every step of ``episodes`` episodes (env seeds ``seed``, ``seed + 1``, ...)
    when every learning agent takes ``planar_action`` of its force; ``infos`` by agent name (the wrapped
    env's ``score``, ``individual_reward``, ...)."""
    env = make_parallel_env(env_id, **dict(env_kwargs or {}))
    world = env.unwrapped.world
    for ep in range(episodes):
        env.reset(seed=seed + ep)
        while env.agents:
            by_name = forces(world)
            _, _, _, _, infos = env.step({name: planar_action(by_name[name]) for name in env.agents})
            yield ep, infos


def scripted_scores(env_id: str, episodes: int, forces: Forces, seed: int = 0,
                    env_kwargs: Mapping[str, Any] | None = None) -> np.ndarray:
    """The score of each of ``episodes`` episodes (``scripted_steps``): the wrapped env's ``score`` summed
    over the agents and steps, as every table here reports it."""
    scores = np.zeros(episodes)
    for ep, infos in scripted_steps(env_id, episodes, forces, seed, env_kwargs):
        scores[ep] += sum(info["score"] for info in infos.values())
    return scores
