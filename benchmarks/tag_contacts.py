"""Where a tag score comes from: contact statistics of trained predators beside tag_scripted's controllers.

    python benchmarks/tag_contacts.py --env tag-3v1 --model logs/magac-dd/tag-3v1_1/tag-3v1.zip --algo magac-dd
    python benchmarks/tag_contacts.py --env tag-3v1 --law surround --standoff 0.11

Runs ``--episodes`` seeded episodes (seeds ``--seed`` on; the model deterministic, its run's env kwargs
from ``config.yml`` beside the zip) and reports, per predator and episode: its contact steps (steps
touching a prey; the score is 10 x the predators x their summed contacts), the step of its first contact,
the share of the steps from there on spent in contact, the episodes it never touches a prey, and the
steps on which it overlaps another predator (mpe2's soft contact pushes them apart), and the steps on which
it is in a pincer (it and another predator touch a prey from opposite sides, as ``pincer_bonus`` counts
them; overlaps and pincers on steps 1-24, since the VecEnv copy resets inside the 25th). Contacts are read
from the individual reward (``reward: individual``: +10 for each contact of this predator).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from tag_scripted import controller, predator_forces

from sb3_magac.runs import load_model
from sb3_magac.wrappers import make_vec_env
from sb3_magac.wrappers.scenarios import TAG_SHAPING, pincer_count
from sb3_magac.wrappers.scripted import planar_action

Act = Callable[[np.ndarray, Any], np.ndarray]  # (observations (P, obs), world) -> actions (P, act)


def contact_stats(env_id: str, act: Act, episodes: int, seed: int, env_kwargs: dict) -> dict[str, float]:
    """Contact statistics of ``act`` over ``episodes`` episodes of one env copy (see the module's doc)."""
    # contacts are read from the individual reward: unshaped, whatever the run trained on
    unshaped = {"reward": "individual", **dict.fromkeys(TAG_SHAPING, 0)}
    venv = make_vec_env(env_id, n_envs=1, seed=seed, **{**env_kwargs, **unshaped})
    world = venv.get_attr("world", [0])[0]  # the copy runs in this process: its live mpe2 world
    scenario = venv.get_attr("scenario", [0])[0]
    hunters = [a for a in world.agents if a.adversary]
    prey = [a for a in world.agents if not a.adversary]
    obs, hits, overlaps, pincers = venv.reset(), [], [], []
    for _ in range(episodes):
        hit, overlap, pincer = np.zeros((len(hunters), 25)), np.zeros(len(hunters)), np.zeros(len(hunters))
        for t in range(25):
            obs, rew, dones, _ = venv.step(act(obs, world))
            hit[:, t] = rew / 10.0
            if not dones.all():  # the copy resets inside the last step: its world is the next episode's
                pos = np.array([h.state.p_pos for h in hunters])
                dist = np.linalg.norm(pos[:, None] - pos[None], axis=-1) + np.eye(len(hunters))
                overlap += (dist < 2 * hunters[0].size).any(axis=1)
                pincer += [any(pincer_count(scenario, h, p, [o for o in hunters if o is not h]) for p in prey)
                           for h in hunters]
        assert dones.all(), "tag episodes are 25 steps"
        hits.append(hit)
        overlaps.append(overlap)
        pincers.append(pincer)
    hits_a = np.concatenate(hits)  # (episodes * P, 25): contacts of each predator and episode, per step
    touched = hits_a.sum(1) > 0
    first = np.argmax(hits_a > 0, axis=1)
    after = [row[f:].astype(bool).mean() for row, f in zip(hits_a[touched], first[touched], strict=True)]
    return {"contact steps": float(hits_a.sum(1).mean()), "first contact step": float(first[touched].mean() + 1),
            "in contact after it": float(np.mean(after)), "never touches": float(1 - touched.mean()),
            "overlap steps": float(np.concatenate(overlaps).mean()),
            "pincer steps": float(np.concatenate(pincers).mean())}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="tag-3v1")
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--model", type=Path, help="a trained model zip (else --law)")
    parser.add_argument("--algo", default="magac-dd")
    parser.add_argument("--law", default="surround", help="tag_scripted's law, without --model")
    parser.add_argument("--standoff", type=float, default=0.11)
    args = parser.parse_args()
    env_kwargs: dict = {}
    if args.model is not None:
        config = args.model.parent / "config.yml"
        if config.exists():
            env_kwargs = dict(yaml.safe_load(config.read_text()).get("env_kwargs") or {})
        model = load_model(args.algo, args.model, device="cpu")

        def act(obs: np.ndarray, world: Any) -> np.ndarray:
            return model.predict(obs, deterministic=True)[0]
        name = f"{args.algo} {args.model}"
    else:
        forces = controller(args.law, "nearest", args.standoff)

        def act(obs: np.ndarray, world: Any) -> np.ndarray:
            return np.stack([planar_action(f) for f in predator_forces(world, forces).values()])
        name = f"{args.law} (standoff {args.standoff:g})"
    stats = contact_stats(args.env, act, args.episodes, args.seed, env_kwargs)
    print(f"{args.env}, {args.episodes} episodes, {name}: " + ", ".join(f"{k} {v:.2f}" for k, v in stats.items()))


if __name__ == "__main__":
    main()
