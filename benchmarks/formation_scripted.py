"""How high can a formation-N score go? Centralized scripted controllers on the benchmark's own score.

    python benchmarks/formation_scripted.py [--env formation-3] [--episodes 1000] [--gains 10:2 15:3]

Each controller sees the whole world (every agent's position and velocity), which no learned actor here
does in that form, and steers each agent to a slot of the ring of radius 0.5 around the landmark with a
PD force ``kp * (slot - p) - kd * v`` clipped to the action box. Slots are assigned by a Hungarian
matching of agents to the ring's N points, the ring turned either as mpe2's reward anchors it (at the
agent of smallest angle, ``anchor``) or to the turn of least summed distance (60 turns searched,
``best-turn``). The score is the one every table reports (formation: ``N * sum_t shared``, summed from the
wrapped env's ``score`` over the agents and the 25 steps of an episode), over ``--episodes`` seeded
episodes, mean and 95% CI (the tables' Student-t). ../shared/REFERENCE.md's scripted bar (-10.4 on
formation-3) is one such controller; this script shows how far the best of a small grid of them gets.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np
from scripted_episodes import matched_ring, scripted_scores

from sb3_magac.common.evaluation import confidence_interval

RADIUS = 0.5  # mpe2 simple_formation's TARGET_RADIUS


def assigned_slots(pos: np.ndarray, center: np.ndarray, mode: str) -> np.ndarray:
    """Each agent's slot ``(N, 2)``: Hungarian matching to the ring turned by ``mode``."""
    rel = pos - center
    if mode == "anchor":  # as mpe2's reward turns it: at the agent of smallest angle in [0, 2 pi)
        turns = [float(np.min(np.mod(np.arctan2(rel[:, 1], rel[:, 0]), 2 * np.pi)))]
    else:
        turns = list(np.linspace(0, 2 * np.pi / len(pos), 60, endpoint=False))
    return matched_ring(pos, center, RADIUS, turns)


def episode_scores(env_id: str, episodes: int, kp: float, kd: float, mode: str, seed: int) -> np.ndarray:
    """The score of each of ``episodes`` episodes (seeds ``seed``, ``seed + 1``, ...) under one controller."""
    def forces(world: Any) -> dict[str, np.ndarray]:
        pos = np.array([a.state.p_pos for a in world.agents])
        vel = np.array([a.state.p_vel for a in world.agents])
        force = np.clip(kp * (assigned_slots(pos, world.landmarks[0].state.p_pos, mode) - pos) - kd * vel, -1, 1)
        return {a.name: f for a, f in zip(world.agents, force, strict=True)}
    return scripted_scores(env_id, episodes, forces, seed)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="formation-3")
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--gains", nargs="+", default=["5:1", "10:2", "15:3", "20:4"], help="kp:kd pairs")
    args = parser.parse_args()
    if not args.env.startswith("formation-"):
        parser.error(f"--env must be a formation-N id, got {args.env!r}")
    print(f"| controller | kp | kd | {args.env} score ({args.episodes} episodes) |\n|---|---:|---:|---|")
    for mode in ("anchor", "best-turn"):
        for gains in args.gains:
            kp, kd = (float(g) for g in gains.split(":"))
            s = episode_scores(args.env, args.episodes, kp, kd, mode, args.seed)
            print(f"| {mode} | {kp:g} | {kd:g} | {s.mean():.2f} ± {confidence_interval(s):.2f} |", flush=True)


if __name__ == "__main__":
    main()
