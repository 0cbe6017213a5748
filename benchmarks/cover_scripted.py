"""How far can scripted cover-N agents get, on the whole world and on what the zoo's observation shows?

    python benchmarks/cover_scripted.py [--env cover-10] [--episodes 1000] [--laws hungarian local]
        [--gains 5:1 10:2 15:3] [--agents 2] [--landmarks 3]

Each agent steers to one landmark with the PD force of ``formation_scripted.py`` (``kp * (target - p) -
kd * v``, clipped to the action box), the landmark chosen afresh every step by one of five laws:
``hungarian`` matches all agents to all landmarks (it sees the whole world: REFERENCE.md's scripted bar);
``nearest`` takes the agent's nearest landmark (no coordination); ``local`` sees only what the zoo's
fixed-size observation of cover-10 holds (``num_agent_neighbors`` nearest agents and
``num_landmark_neighbors`` nearest landmarks, ``--agents`` / ``--landmarks``): it matches itself and the
agents it sees to the landmarks it sees (Hungarian; the distances between them follow from the relative
positions it observes) and takes its own match; ``local-yield`` takes its nearest visible landmark that no
visible agent is nearer to, else its nearest; ``local-2hop`` is ``local`` over what one round of messages
from the agents it sees would add (those agents, the agents and landmarks they see, the matching over all
of them): the information a graph layer over each agent's observed neighbours could carry. Where the view
is the whole world (cover-3 with the defaults) the local laws are ``hungarian``. The score is the one
every table reports (cover: team + individual, summed from the wrapped env's ``score`` over the agents and
the 25 steps), over ``--episodes`` seeded episodes, mean and 95% CI over episodes (the tables'
Student-t). A scripted law is a lower bound on what its inputs allow, not a ceiling.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment
from scripted_episodes import scripted_scores

from sb3_magac.common.evaluation import confidence_interval

Chooser = Callable[[np.ndarray, np.ndarray], np.ndarray]  # (agent positions (N, 2), landmarks (M, 2)) -> (N,)
LAWS = ("hungarian", "nearest", "local", "local-yield", "local-2hop")


def hungarian(pos: np.ndarray, marks: np.ndarray) -> np.ndarray:
    """Each agent's landmark in a matching of least summed distance over the whole world."""
    dist = np.linalg.norm(pos[:, None] - marks[None], axis=-1)
    rows, cols = linear_sum_assignment(dist)
    choice = dist.argmin(axis=1)  # agents left over when N > M take their nearest
    choice[rows] = cols
    return choice


def views(pos: np.ndarray, marks: np.ndarray, n_agents: int, n_marks: int) -> tuple[np.ndarray, np.ndarray]:
    """What each agent's fixed-size observation shows: the indices of its ``n_agents`` nearest other agents
    ``(N, n_agents)`` and of its ``n_marks`` nearest landmarks ``(N, n_marks)``, nearest first."""
    apart = np.linalg.norm(pos[:, None] - pos[None], axis=-1)
    np.fill_diagonal(apart, np.inf)
    to_marks = np.linalg.norm(pos[:, None] - marks[None], axis=-1)
    return np.argsort(apart, axis=1)[:, :n_agents], np.argsort(to_marks, axis=1)[:, :n_marks]


def local_chooser(law: str, n_agents: int, n_marks: int) -> Chooser:
    """``local``, ``local-yield`` or ``local-2hop``: each agent's choice from its own view (and, for
    ``local-2hop``, the views of the agents in it)."""
    def choose(pos: np.ndarray, marks: np.ndarray) -> np.ndarray:
        seen_agents, seen_marks = views(pos, marks, n_agents, n_marks)
        choice = np.empty(len(pos), dtype=int)
        for i in range(len(pos)):
            group, in_view = np.concatenate([[i], seen_agents[i]]), seen_marks[i]
            if law == "local-2hop":
                group = np.concatenate([group, np.setdiff1d(seen_agents[group].ravel(), group)])
                in_view = np.unique(seen_marks[group].ravel())
            dist = np.linalg.norm(pos[group][:, None] - marks[in_view][None], axis=-1)
            if law == "local-yield":  # the nearest landmark in view that no agent in view is nearer to
                free = np.flatnonzero(dist[0] <= dist[1:].min(axis=0, initial=np.inf))
                choice[i] = in_view[free[0] if len(free) else 0]
            else:
                rows, cols = linear_sum_assignment(dist)
                mine = cols[rows == 0]
                choice[i] = in_view[mine[0] if len(mine) else dist[0].argmin()]
        return choice
    return choose


def chooser(law: str, n_agents: int, n_marks: int) -> Chooser:
    """The landmark chooser of ``law``."""
    if law == "hungarian":
        return hungarian
    if law == "nearest":
        return lambda pos, marks: np.linalg.norm(pos[:, None] - marks[None], axis=-1).argmin(axis=1)
    return local_chooser(law, n_agents, n_marks)


def pd_forces(choose: Chooser, kp: float, kd: float) -> Callable[[Any], dict[str, np.ndarray]]:
    """world -> each agent's PD force ``kp (target - p) - kd v``, clipped to the action box, towards the
    landmark ``choose`` gives it this step."""
    def forces(world: Any) -> dict[str, np.ndarray]:
        pos = np.array([a.state.p_pos for a in world.agents])
        vel = np.array([a.state.p_vel for a in world.agents])
        marks = np.array([lm.state.p_pos for lm in world.landmarks])
        force = np.clip(kp * (marks[choose(pos, marks)] - pos) - kd * vel, -1, 1)
        return {a.name: f for a, f in zip(world.agents, force, strict=True)}
    return forces


def episode_scores(env_id: str, episodes: int, choose: Chooser, kp: float, kd: float, seed: int) -> np.ndarray:
    """The score of each of ``episodes`` episodes (seeds ``seed``, ``seed + 1``, ...) under one law."""
    return scripted_scores(env_id, episodes, pd_forces(choose, kp, kd), seed)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="cover-10")
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--laws", nargs="+", default=list(LAWS), choices=LAWS)
    parser.add_argument("--gains", nargs="+", default=["5:1", "10:2", "15:3"], help="kp:kd pairs")
    parser.add_argument("--agents", type=int, default=2, help="local laws: the nearest agents an agent sees")
    parser.add_argument("--landmarks", type=int, default=3, help="local laws: the nearest landmarks it sees")
    args = parser.parse_args()
    if not args.env.startswith("cover-"):
        parser.error(f"--env must be a cover-N id, got {args.env!r}")
    print(f"| law | kp | kd | {args.env} score ({args.episodes} episodes) |\n|---|---:|---:|---|")
    for law in args.laws:
        for gains in args.gains:
            kp, kd = (float(g) for g in gains.split(":"))
            s = episode_scores(args.env, args.episodes, chooser(law, args.agents, args.landmarks), kp, kd, args.seed)
            print(f"| {law} | {kp:g} | {kd:g} | {s.mean():.2f} ± {confidence_interval(s):.2f} |", flush=True)


if __name__ == "__main__":
    main()
