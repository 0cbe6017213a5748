"""``sb3-magac`` (also ``python -m sb3_magac``): the command line.

Sub-commands so far: ``demo`` (the README's main job). Errors a user can cause end in one line and
exit code 2.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import torch as th

from .experiment import RunConfig, plot_monitor, train

# the fastest-learning cover-3 setting measured (docs/results.md); the same as tests/test_learning.py
DEMO_KWARGS = {"gamma": 0.95, "global_reward": "reward",
               "policy_kwargs": {"hidden_dim": 64, "net_arch": [64, 64], "n_graph_layers": 0}}


def _threads(n: int) -> None:
    """Small networks run faster and steadier on one thread (measured: see README); ``--threads`` overrides."""
    th.set_num_threads(max(1, n))


def cmd_demo(args: argparse.Namespace) -> int:
    """Train MAGAC on the default scenario, save the zip, print its score beside random, plot."""
    _threads(args.threads)
    out = Path(args.out)
    if (out / "monitor.csv").exists():
        (out / "monitor.csv").unlink()  # a fresh curve for a fresh run
    config = RunConfig(env_id=args.env, env_steps=args.env_steps, n_envs=args.n_envs, seed=args.seed, out_dir=out,
                       algo_kwargs=DEMO_KWARGS, eval_episodes=args.eval_episodes, progress_bar=not args.no_progress)
    t0 = time.time()
    copies = f"{args.n_envs} cop{'y' if args.n_envs == 1 else 'ies'}"
    print(f"training MAGAC on {args.env} for {args.env_steps} env steps "
          f"({args.env_steps // 25} episodes of 25 steps, {copies}, seed {args.seed})", flush=True)
    res = train(config)
    png = plot_monitor(res["monitor"], out / "learning_curve.png", f"MAGAC on {args.env}",
                       {"random": res["random"], "final (deterministic)": res["score"]})
    print(f"model:   {res['model']}\n"
          f"score:   {res['score']:.1f} ± {res['score_ci']:.1f} (95% CI, {args.eval_episodes} episodes)\n"
          f"random:  {res['random']:.1f} ± {res['random_ci']:.1f}\n"
          f"curve:   {png}\n"
          f"time:    {time.time() - t0:.0f} s", flush=True)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sb3-magac", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="a short MAGAC run on cover-3: model zip, score, learning curve")
    demo.add_argument("--env", default="cover-3")
    demo.add_argument("--env-steps", type=int, default=25_000)
    demo.add_argument("--n-envs", type=int, default=1)
    demo.add_argument("--seed", type=int, default=0)
    demo.add_argument("--eval-episodes", type=int, default=200)
    demo.add_argument("--out", default="demo-run")
    demo.add_argument("--threads", type=int, default=1)
    demo.add_argument("--no-progress", action="store_true")
    demo.set_defaults(func=cmd_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, TypeError, FileNotFoundError) as err:
        print(f"sb3-magac: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("sb3-magac: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
