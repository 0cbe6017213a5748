"""Env steps per second of ``MultiAgentVecEnv``: raw mpe2 (the baseline), in-process, and subprocess modes.

    python benchmarks/vec_env_throughput.py [--env cover-3] [--n-envs 8] [--seconds 5]

All rows run in this one command with random actions; the ratio column is against raw mpe2 stepping the
same number of copies in a Python loop (its ``aec_to_parallel`` ParallelEnv).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from sb3_magac.wrappers import make_parallel_env, make_vec_env, parse_env_id


def raw_rate(env_id: str, n_envs: int, seconds: float) -> float:
    import importlib

    spec = parse_env_id(env_id)
    mod = importlib.import_module(f"mpe2.{spec.module}")  # the newest installed version of the family
    envs = [mod.parallel_env(continuous_actions=True, max_cycles=25, **spec.fixed) for _ in range(n_envs)]
    for e in envs:
        e.reset(seed=0)
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for e in envs:
            if not e.agents:
                e.reset()
            e.step({a: e.action_space(a).sample() for a in e.agents})
        steps += n_envs
    return steps / (time.perf_counter() - t0)


def vec_rate(env_id: str, n_envs: int, n_procs: int, seconds: float) -> float:
    venv = make_vec_env(env_id, n_envs=n_envs, seed=0, n_procs=n_procs)
    venv.reset()
    rng = np.random.default_rng(0)
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        venv.step(rng.uniform(0, 1, size=(venv.num_envs, 5)).astype(np.float32))
        steps += n_envs
    rate = steps / (time.perf_counter() - t0)
    venv.close()
    return rate


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--env", default="cover-3")
    ap.add_argument("--n-envs", type=int, default=8)
    ap.add_argument("--seconds", type=float, default=5.0)
    args = ap.parse_args()
    make_parallel_env(args.env).close()
    base = raw_rate(args.env, args.n_envs, args.seconds)
    print(f"{args.env}, {args.n_envs} copies, random actions\n| mode | env steps/s | x raw mpe2 |\n|---|---|---|")
    print(f"| raw mpe2 ParallelEnv loop | {base:.0f} | 1.00 |")
    for n_procs in (0, 2):
        r = vec_rate(args.env, args.n_envs, n_procs, args.seconds)
        print(f"| MultiAgentVecEnv n_procs={n_procs} | {r:.0f} | {r / base:.2f} |", flush=True)


if __name__ == "__main__":
    main()
