"""Does one predator gain, on its own contacts, by leaving the others' play? A unilateral-deviation table.

    python benchmarks/tag_deviation.py [--env tag-3v1] [--episodes 1000] [--pairs track:track surround:track ...]

Each pair ``A:B`` gives predator 0 tag_scripted's law ``A`` and every other predator law ``B`` (the laws
see the whole world; ``surround``'s slot matching is over all the predators whatever laws they follow, so
``surround:track`` is one predator taking the free side of a prey that the others track). Reported per
pair, over ``--episodes`` seeded episodes (the prey's random actions seeded by the env): the deviator's
contact steps (its individual reward / 10, what MAGAC-DD's local critic and SAC learn on tag), the others'
mean, and the score (+10 to every predator per contact), each mean ± 95% CI over episodes. If ``A:B``
gives predator 0 fewer contacts than ``B:B``, then against predators playing ``B`` the move to ``A`` does
not pay on the individual reward: ``B`` is stable against it for learners of that reward.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np
from scripted_episodes import scripted_steps
from tag_scripted import LAWS, controller, predator_forces

from sb3_magac.common.evaluation import confidence_interval

STANDOFF = {"pursue": 0.0, "track": 0.0, "deadbeat": 0.1, "surround": 0.11, "roles": 0.11}  # each law's best


def deviation(env_id: str, episodes: int, law0: str, law_rest: str, seed: int = 0) -> dict[str, np.ndarray]:
    """Per episode: predator 0's contact steps, the other predators' mean contact steps, the score."""
    forces0, forces_rest = (controller(law, "nearest", STANDOFF[law]) for law in (law0, law_rest))

    def mixed(world: Any) -> dict[str, np.ndarray]:  # predator 0 by its law, the others by theirs
        first, rest = predator_forces(world, forces0), predator_forces(world, forces_rest)
        return {**rest, next(iter(first)): next(iter(first.values()))}

    out = {k: np.zeros(episodes) for k in ("deviator", "others", "score")}
    for ep, infos in scripted_steps(env_id, episodes, mixed, seed):
        hits = np.array([info["individual_reward"] / 10.0 for info in infos.values()])  # predators in order
        out["deviator"][ep] += hits[0]
        out["others"][ep] += hits[1:].mean()
        out["score"][ep] += sum(info["score"] for info in infos.values())
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="tag-3v1")
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--pairs", nargs="+", default=["track:track", "surround:track", "deadbeat:track",
                                                        "surround:surround", "track:surround"])
    args = parser.parse_args()
    for pair in args.pairs:
        laws = pair.split(":")
        if len(laws) != 2 or not set(laws) <= set(LAWS):
            parser.error(f"a pair is <law of predator 0>:<law of the others>, laws {LAWS}; got {pair!r}")
    print(f"| predator 0 : the others | predator 0's contact steps | its gain over B:B (paired) | the others' "
          f"(mean) | {args.env} score ({args.episodes} episodes) |\n|---|---:|---:|---:|---:|")
    done: dict[str, dict[str, np.ndarray]] = {}
    for pair in args.pairs:
        law0, rest = pair.split(":")
        for key in (f"{rest}:{rest}", pair):  # the same seeded episodes: the gain is a paired difference
            if key not in done:
                done[key] = deviation(args.env, args.episodes, *key.split(":"), seed=args.seed)
        r, gain = done[pair], done[pair]["deviator"] - done[f"{rest}:{rest}"]["deviator"]
        columns = (r["deviator"], gain, r["others"], r["score"])
        cells = [f"{x.mean():.2f} ± {confidence_interval(x):.2f}" for x in columns]
        print(f"| {pair} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
