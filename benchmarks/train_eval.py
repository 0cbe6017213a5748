"""Train one MAGAC configuration and report its score along the way (a measurement, never a test).

    python benchmarks/train_eval.py --env cover-3 --env-steps 30000 --n-envs 4 \
        --kwargs '{"dual_critic": true}' --policy-kwargs '{"hidden_dim": 64}' --out runs/x.json

Prints one JSON line per evaluation (env steps, wall seconds, mean/std score over ``--eval-episodes``
whole episodes with deterministic actions on fixed evaluation seeds) and writes them to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback

from sb3_magac import MAGAC
from sb3_magac.wrappers import make_vec_env


def evaluate_score(model: MAGAC, env_id: str, episodes: int, seed: int = 10_000, **env_kwargs) -> tuple[float, float]:
    """Mean and std of the episode score over ``episodes`` whole episodes (deterministic actions)."""
    n_envs = min(episodes, 10)
    env = make_vec_env(env_id, n_envs=n_envs, seed=seed, **env_kwargs)
    obs, scores = env.reset(), []
    while len(scores) < episodes:
        obs, _, dones, infos = env.step(model.predict(obs, deterministic=True)[0])
        scores += [infos[e * env.num_agents]["episode"]["r"] for e in range(n_envs) if dones[e * env.num_agents]]
    env.close()
    return float(np.mean(scores[:episodes])), float(np.std(scores[:episodes]))


class ScoreLogger(BaseCallback):
    def __init__(self, env_id: str, every: int, episodes: int, rows: list, env_kwargs: dict) -> None:
        super().__init__()
        self.env_id, self.every, self.episodes, self.rows, self.env_kwargs = env_id, every, episodes, rows, env_kwargs
        self.t0, self.next = time.time(), every

    def _on_step(self) -> bool:
        env_steps = self.num_timesteps // self.training_env.num_agents
        if env_steps >= self.next:
            self.next += self.every
            mean, std = evaluate_score(self.model, self.env_id, self.episodes, **self.env_kwargs)
            row = {"env_steps": env_steps, "wall_s": round(time.time() - self.t0, 1), "score": round(mean, 2),
                   "std": round(std, 2), "updates": self.model._n_updates}
            self.rows.append(row)
            print(json.dumps(row), flush=True)
        return True


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--env", default="cover-3")
    ap.add_argument("--env-steps", type=int, default=30_000)
    ap.add_argument("--n-envs", type=int, default=1)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--kwargs", default="{}")
    ap.add_argument("--policy-kwargs", default="{}")
    ap.add_argument("--env-kwargs", default="{}")
    ap.add_argument("--eval-every", type=int, default=5000, help="env steps")
    ap.add_argument("--eval-episodes", type=int, default=100)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    th.set_num_threads(args.threads)
    env_kwargs = json.loads(args.env_kwargs)
    env = make_vec_env(args.env, n_envs=args.n_envs, seed=args.seed, **env_kwargs)
    model = MAGAC("GraphPolicy", env, seed=args.seed, policy_kwargs=json.loads(args.policy_kwargs),
                  **json.loads(args.kwargs))
    rows: list = []
    t0 = time.time()
    model.learn(args.env_steps * env.num_agents, callback=ScoreLogger(args.env, args.eval_every,
                                                                      args.eval_episodes, rows, env_kwargs))
    result = {"args": vars(args), "wall_s": round(time.time() - t0, 1), "curve": rows,
              "final": rows[-1] if rows else None}
    print(json.dumps({"final": result["final"], "wall_s": result["wall_s"]}), flush=True)
    if args.out:
        with open(args.out, "w") as f:
            json.dump(result, f, indent=1)


if __name__ == "__main__":
    main()
