"""Where cover-N agents lose their score: a trained model beside the scripted laws, step by step.

    python benchmarks/cover_gap.py [--model RUN/cover-10.zip --algo magac] [--laws local hungarian]
        [--env cover-10] [--episodes 200] [--gains 15:3]

The same seeded episodes (env seeds ``--seed``, ``--seed + 1``, ...) are played by the model (its
deterministic actions on the observations of the env kwargs it was trained with, ``config.yml`` beside the
zip) and by each scripted law of ``cover_scripted.py`` (the PD force to the landmark it chooses). For each
player, mean over episodes: the score (the one every table reports, ± the 95% CI over episodes); its two
parts, the coverage term (``-N`` times the sum over steps of ``D_t``, the summed distance from each landmark
to its nearest agent: every agent-step scores the team's ``-D_t``) and the collision term (the rest, each
agent's own collisions); ``D_t`` at a few
steps (how fast the agents spread, and where they settle); the agents' mean speed over steps 1-5 (how hard
they push off: the action box allows the same force to every player); and at the last step the landmarks
with no agent
within ``--near`` (0.1: an agent's radius is 0.15) and the landmarks two or more agents are nearest to.
A look at where a learner stops short of a rule, not a score to compare with the tables' 1000 episodes.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from cover_scripted import LAWS, chooser, pd_forces

from sb3_magac.common.evaluation import confidence_interval
from sb3_magac.runs import load_model, saved_env_kwargs
from sb3_magac.wrappers import make_parallel_env, make_vec_env
from sb3_magac.wrappers.scripted import planar_action

STEPS = (1, 3, 5, 10, 15, 25)  # the steps whose D_t the table shows
Player = Callable[[Any, dict[str, np.ndarray]], dict[str, np.ndarray]]  # (world, observations) -> actions


def coverage(world: Any) -> tuple[float, np.ndarray]:
    """``D_t`` (the summed distance from each landmark to its nearest agent) and each landmark's distances
    to the agents ``(M, N)``."""
    pos = np.array([a.state.p_pos for a in world.agents])
    marks = np.array([lm.state.p_pos for lm in world.landmarks])
    dist = np.linalg.norm(marks[:, None] - pos[None], axis=-1)
    return float(dist.min(axis=1).sum()), dist


def law_player(law: str, kp: float, kd: float) -> Player:
    """``cover_scripted.py``'s law ``law`` (its defaults: 2 agents and 3 landmarks in view) at gains kp:kd."""
    forces = pd_forces(chooser(law, 2, 3), kp, kd)

    def act(world: Any, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        return {name: planar_action(f) for name, f in forces(world).items()}
    return act


def model_player(model: Any) -> Player:
    """The model's deterministic actions, every agent's observation in the env's agent order."""
    def act(world: Any, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        names = list(obs)
        actions, _ = model.predict(np.stack([obs[n] for n in names]), deterministic=True)
        return dict(zip(names, actions, strict=True))
    return act


def play(env_id: str, env_kwargs: dict[str, Any], player: Player, episodes: int, seed: int,
         near: float) -> dict[str, np.ndarray]:
    """Per episode: ``score``, ``coverage_term``, ``D`` at every step ``(episodes, T)``, ``speed`` (the agents'
    mean speed over the first 5 steps), ``uncovered`` and ``shared`` at the last step."""
    env = make_parallel_env(env_id, **env_kwargs)
    world = env.unwrapped.world
    out: dict[str, list] = {"score": [], "coverage_term": [], "D": [], "speed": [], "uncovered": [], "shared": []}
    for ep in range(episodes):
        obs, _ = env.reset(seed=seed + ep)
        score, ds, speeds, dist = 0.0, [], [], np.zeros((0, 0))
        while env.agents:
            obs, _, _, _, infos = env.step(player(world, obs))
            score += sum(info["score"] for info in infos.values())
            d, dist = coverage(world)
            ds.append(d)
            speeds.append(np.mean([np.linalg.norm(a.state.p_vel) for a in world.agents]))
        nearest = dist.argmin(axis=1)  # each landmark's nearest agent
        out["score"].append(score)
        out["coverage_term"].append(-len(world.agents) * sum(ds))
        out["D"].append(ds)
        out["speed"].append(np.mean(speeds[:5]))
        out["uncovered"].append(int((dist.min(axis=1) > near).sum()))
        out["shared"].append(len(nearest) - len(set(nearest.tolist())))
    return {k: np.asarray(v, dtype=float) for k, v in out.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", type=Path, help="a trained model zip (its config.yml beside it)")
    parser.add_argument("--algo", default="magac")
    parser.add_argument("--laws", nargs="*", default=["local", "hungarian"], choices=LAWS)
    parser.add_argument("--gains", default="15:3", help="the laws' kp:kd (cover_scripted.py's best on cover-10)")
    parser.add_argument("--env", default="cover-10")
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--near", type=float, default=0.1)
    args = parser.parse_args()
    env_kwargs: dict[str, Any] = {}
    players: list[tuple[str, Player]] = []
    if args.model is not None:
        env_kwargs = saved_env_kwargs(args.model)
        model = load_model(args.algo, args.model, env=make_vec_env(args.env, n_envs=1, **env_kwargs), device="cpu")
        players.append((f"{args.algo} {args.model.parent.name}", model_player(model)))
    kp, kd = (float(g) for g in args.gains.split(":"))
    players += [(f"{law} {kp:g}:{kd:g}", law_player(law, kp, kd)) for law in args.laws]
    print(f"{args.env}, {args.episodes} episodes (seeds {args.seed}-{args.seed + args.episodes - 1}), env kwargs "
          f"{env_kwargs}\n")
    steps = " | ".join(f"D at {t}" for t in STEPS)
    print(f"| player | score | coverage term | collision term | {steps} | speed, steps 1-5 | uncovered at the end "
          "| shared |")
    print("|---|---:|---:|---:|" + "---:|" * len(STEPS) + "---:|---:|---:|")
    for name, player in players:
        r = play(args.env, env_kwargs, player, args.episodes, args.seed, args.near)
        d = " | ".join(f"{r['D'][:, t - 1].mean():.2f}" for t in STEPS)
        print(f"| {name} | {r['score'].mean():.2f} ± {confidence_interval(r['score']):.2f} | "
              f"{r['coverage_term'].mean():.2f} | {(r['score'] - r['coverage_term']).mean():.2f} | {d} | "
              f"{r['speed'].mean():.3f} | "
              f"{r['uncovered'].mean():.2f} | {r['shared'].mean():.2f} |", flush=True)


if __name__ == "__main__":
    main()
