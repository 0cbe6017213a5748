"""How high can a tag score go against the random prey? Scripted predators on the benchmark's own score.

    python benchmarks/tag_scripted.py [--env tag-3v1] [--episodes 1000] [--laws deadbeat surround] [--standoffs 0 0.1]

Each predator sees the whole world (every position and velocity) and steers at a prey, by one of four
laws: ``pursue`` pushes at full force along the line to the point ``q = p_q + 0.2 v_q`` ahead of the prey
(in the spirit of REFERENCE.md's scripted row, "every predator chases the nearest prey"); ``track`` is a PD
force ``kp * (q - p) + kd * (v_q - v)`` on that point (the prey's velocity matched once there); ``deadbeat`` inverts
mpe2's step (``x' = x + v dt``, then ``v' = (1 - damping) v + u dt``) to put the predator, two steps on,
where the prey will be if its random force averages out, so the force lands it there in one move where it
can (clipped to the action box); ``surround`` is ``deadbeat`` onto evenly spaced slots of a ring round the
prey, one per predator that takes it (``surround_slots``), so they close in from every side instead of
piling up on one: the one law here in which the predators coordinate. Each law stops ``standoff`` short of
the prey's centre (surround: the ring's radius; contact: centres closer than 0.125), since mpe2's soft
contact pushes apart whatever overlaps. With several prey each
predator takes the nearest (``nearest``) or the prey of a balanced Hungarian matching (``split``:
predator k of the matching's order to prey k mod M). The score is the one every table reports (tag: the
predators' summed mpe2 rewards, +10 for every predator-prey contact), summed from the wrapped env's
``score`` over the predators and the 25 steps, over ``--episodes`` seeded episodes (the prey's random
actions seeded by the env), mean and 95% CI over episodes (the tables' Student-t). ``--prey flee`` plays
them against the scripted prey that runs from the nearest predator (``FleePolicy``) instead.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment
from scripted_episodes import matched_ring, scripted_scores

from sb3_magac.common.evaluation import confidence_interval

Controller = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray]


def targets(pred: np.ndarray, prey: np.ndarray, assign: str) -> np.ndarray:
    """The index of each predator's prey ``(P,)``: the nearest, or a balanced matching (``split``)."""
    dist = np.linalg.norm(pred[:, None] - prey[None], axis=-1)  # (P, M)
    if assign == "nearest" or len(prey) == 1:
        return dist.argmin(1)
    slots = np.arange(len(pred)) % len(prey)  # each prey gets P / M slots
    rows, cols = linear_sum_assignment(dist[:, slots])
    out = np.empty(len(pred), dtype=int)
    out[rows] = slots[cols]
    return out


RINGS = ("surround", "roles")  # the laws that aim at a slot on a ring round the prey
LEAD = 0.2  # track's aim: seconds ahead of the prey
LAWS = ("pursue", "track", "deadbeat", "surround", "roles")


def controller(law: str, assign: str, standoff: float = 0.0, kp: float = 10.0, kd: float = 2.0,
               dt: float = 0.1, damping: float = 0.25, accel: float = 3.0) -> Controller:
    """``forces(pred_pos, pred_vel, prey_pos, prey_vel) -> (P, 2)`` in the action box ``[-1, 1]^2``
    (mpe2 multiplies the action by the predator's ``accel``; ``dt`` and ``damping`` are its world's)."""
    if law not in LAWS:
        raise ValueError(f"unknown law {law!r}; use one of {LAWS}")

    def forces(p: np.ndarray, v: np.ndarray, q: np.ndarray, vq: np.ndarray) -> np.ndarray:
        k = targets(p, q, assign)
        if law in ("pursue", "track"):
            aim = q[k] + LEAD * vq[k] - p
        else:  # both two steps on: the predator coasting, the prey's random force averaging to zero
            p, q = p + (2 - damping) * dt * v, q + (2 - damping) * dt * vq
            aim = (surround_slots(p, q, k, standoff, matched=law == "surround") if law in RINGS else q[k]) - p
        if law not in RINGS:
            aim = aim - standoff * aim / (np.linalg.norm(aim, axis=1, keepdims=True) + 1e-8)
        if law == "pursue":  # full force along the line to q, the larger component at 1
            return aim / (np.abs(aim).max(axis=1, keepdims=True) + 1e-8)
        if law == "track":
            return np.clip(kp * aim + kd * (vq[k] - v), -1.0, 1.0)
        return np.clip(aim / (dt * dt * accel), -1.0, 1.0)  # the force that moves the predator by `aim`
    return forces


def surround_slots(pred: np.ndarray, prey: np.ndarray, k: np.ndarray, radius: float, turns: int = 12,
                   matched: bool = True) -> np.ndarray:
    """Each predator's slot ``(P, 2)`` on a ring of ``radius`` round its prey, one slot per predator of that
    prey, evenly spaced: the Hungarian matching over ``turns`` turns of the ring with the least summed
    distance (as formation_scripted's ``best-turn``), so the predators close in from every side; or, not
    ``matched``, slot i (at angle 2 pi i / n) to the i-th of the prey's n predators in index order."""
    goal = np.empty_like(pred)
    for j in np.unique(k):
        mine = np.nonzero(k == j)[0]
        if matched:
            angles = np.linspace(0, 2 * np.pi / len(mine), turns, endpoint=False)
            goal[mine] = matched_ring(pred[mine], prey[j], radius, angles)
        else:
            angle = 2 * np.pi * np.arange(len(mine)) / len(mine)
            goal[mine] = prey[j] + radius * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    return goal


def episode_scores(env_id: str, episodes: int, forces: Controller, seed: int, prey: str = "random") -> np.ndarray:
    """The score of each of ``episodes`` episodes (seeds ``seed``, ``seed + 1``, ...) under ``forces``,
    against the scripted ``prey`` (the env's ``prey`` kwarg)."""
    return scripted_scores(env_id, episodes, lambda world: predator_forces(world, forces), seed, {"prey": prey})


def predator_forces(world: Any, forces: Controller) -> dict[str, np.ndarray]:
    """``forces`` on the world's true state: each predator's force by name."""
    hunters = [a for a in world.agents if a.adversary]
    prey = [a for a in world.agents if not a.adversary]
    state = [np.array([getattr(a.state, key) for a in group])
             for group in (hunters, prey) for key in ("p_pos", "p_vel")]
    return dict(zip((a.name for a in hunters), forces(*state), strict=True))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="tag-3v1")
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--laws", nargs="+", default=list(LAWS), choices=LAWS)
    parser.add_argument("--gains", nargs="+", default=["10:2"], help="track's kp:kd pairs")
    parser.add_argument("--standoffs", nargs="+", type=float, default=[0.0, 0.1], help="stop this short of the prey")
    parser.add_argument("--assign", nargs="+", default=["nearest"], choices=["nearest", "split"])
    parser.add_argument("--prey", default="random", choices=["random", "flee"], help="the scripted prey")
    args = parser.parse_args()
    if not args.env.startswith("tag-"):
        parser.error(f"--env must be a tag-PvQ id, got {args.env!r}")
    title = f"{args.env} score ({args.episodes} episodes, {args.prey} prey)"
    print(f"| law | assign | kp:kd | standoff | {title} |\n|---|---|---|---:|---|")
    for assign in args.assign:
        for law in args.laws:
            for gains in args.gains if law == "track" else ["-"]:
                for standoff in args.standoffs:
                    kp, kd = (float(x) for x in gains.split(":")) if gains != "-" else (0.0, 0.0)
                    forces = controller(law, assign, standoff, kp, kd)
                    s = episode_scores(args.env, args.episodes, forces, args.seed, args.prey)
                    row = f"| {law} | {assign} | {gains} | {standoff:g} |"
                    print(f"{row} {s.mean():.2f} ± {confidence_interval(s):.2f} |", flush=True)


if __name__ == "__main__":
    main()
