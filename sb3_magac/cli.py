"""``sb3-magac`` (also ``python -m sb3_magac``): an rl-baselines3-zoo-like command line for multi-agent runs.

Sub-commands: ``train``, ``evaluate`` / ``enjoy``, ``record-video``, ``plot``, ``tune`` and ``demo`` (the
README's main job). Budgets and frequencies are SB3 timesteps = agent-steps. Errors a user can cause end in
one line on stderr and exit code 2; Ctrl-C saves the model and exits with 130.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import torch as th

from .common.evaluation import confidence_interval, episode_scores
from .experiment import (
    EVAL_SEED,
    RandomAgent,
    TrainSpec,
    atomic_write,
    find_run_dir,
    fit_to_env,
    load_model,
    model_path,
    plot_monitor,
    score,
    train_run,
)
from .hyperparams import ZooError, algo_class, parse_overrides
from .stopping import Stopped, exit_status, stop_signals

# the fastest-learning cover-3 setting measured (docs/results.md), as in tests/test_learning.py; applied on top
# of the zoo's cover-3 entry (mappings merge key by key), so the critic keys pin the fast H=64 mean critic
DEMO_PARAMS = {"gamma": 0.95, "global_reward": "reward", "n_envs": 1,
               "policy_kwargs": {"hidden_dim": 64, "net_arch": [64, 64], "n_graph_layers": 0, "encoder_mode": "critic",
                                 "critic_aggregation": "mean", "critic_graph_layers": 1}}


class CliError(ValueError):
    """A user error found by the command line itself."""


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage block), exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _threads(n: int) -> None:
    """Small networks run faster and steadier on one thread (measured: see README); ``--threads`` overrides."""
    th.set_num_threads(max(1, n))


def _spec(ns: argparse.Namespace, **extra: Any) -> TrainSpec:
    params = parse_overrides(ns.hyperparams, "-params")
    if getattr(ns, "n_timesteps", -1) > 0:
        params["n_timesteps"] = ns.n_timesteps
    if getattr(ns, "n_envs", None):
        params["n_envs"] = ns.n_envs
    return TrainSpec(algo=ns.algo.lower(), env_id=ns.env, log_folder=Path(ns.log_folder), seed=ns.seed,
                     params=params, env_kwargs=parse_overrides(ns.env_kwargs, "--env-kwargs"),
                     eval_episodes=ns.eval_episodes, device=ns.device, **extra)


def _args_record(args: argparse.Namespace) -> dict[str, Any]:
    return {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items() if k != "func"}


def cmd_train(args: argparse.Namespace) -> int:
    """Train into ``<log_folder>/<algo>/<env>_<id>/``: zips, evaluations, monitor.csv, config.yml."""
    _threads(args.threads)
    algo_class(args.algo)
    if args.trained_agent and not Path(args.trained_agent).is_file():
        raise FileNotFoundError(f"-i: model file {args.trained_agent} not found")
    progress = sys.stdout.isatty() if args.progress is None else args.progress
    spec = _spec(args, eval_freq=args.eval_freq, final_episodes=args.final_episodes, save_freq=args.save_freq,
                 save_replay_buffer=args.save_replay_buffer,
                 tensorboard_log=None if args.no_tensorboard else (args.tensorboard_log or ""),
                 progress_bar=progress, trained_agent=Path(args.trained_agent) if args.trained_agent else None,
                 argv=["sb3-magac", *sys.argv[1:]] if args.argv is None else args.argv, args=_args_record(args),
                 verbose=args.verbose)
    res = train_run(spec)
    line = f"model: {res['model']}"
    if "score" in res:
        line += f"  score: {res['score']:.2f} ± {res['score_ci']:.2f} (95% CI, {res['n_episodes']} episodes)"
    print(f"{line}  time: {res['wall_time_s']:.0f} s", flush=True)
    return 0


def _resolve_model(args: argparse.Namespace) -> Path:
    if args.model:
        return Path(args.model)
    train_env = args.train_env or args.env
    run = find_run_dir(Path(args.log_folder), args.algo.lower(), train_env, args.exp_id)
    return model_path(run, train_env, args.load_best, args.load_checkpoint)


def _env_kwargs(args: argparse.Namespace, model: Path) -> dict[str, Any]:
    """The env kwargs the model was trained with (``env_kwargs`` of the ``config.yml`` beside it, as rl-zoo
    reads its saved config), updated by ``--env-kwargs``."""
    import yaml

    config = model.parent / "config.yml"
    saved = (yaml.safe_load(config.read_text()) or {}).get("env_kwargs") or {} if config.is_file() else {}
    if saved:
        print(f"env kwargs of the training run ({config}): {saved}", flush=True)
    return {**saved, **parse_overrides(args.env_kwargs, "--env-kwargs")}


def _record(model: Any, args: argparse.Namespace, env_kwargs: dict[str, Any], out: Path) -> Path:
    """Headless video of ``args.n_episodes`` episodes through ``rgb_array`` frames: GIF (Pillow) or MP4."""
    from .wrappers import make_vec_env

    if out.suffix.lower() not in (".gif", ".mp4"):
        raise CliError(f"--record: {out} must end in .gif or .mp4")
    env = make_vec_env(args.env, n_envs=1, seed=EVAL_SEED + args.seed, render_mode="rgb_array", **env_kwargs)
    try:
        fit_to_env(model, env)
        frames, obs, episodes = [], env.reset(), 0
        frames.append(env.get_images()[0])
        while episodes < args.n_episodes:
            actions, _ = model.predict(obs, deterministic=args.deterministic)
            obs, _, dones, _ = env.step(actions)
            frames.append(env.get_images()[0])
            episodes += int(dones[0])
    finally:
        env.close()
    frames = [np.asarray(f, dtype=np.uint8) for f in frames if f is not None]
    if not frames:
        raise CliError(f"{args.env} rendered no frames in rgb_array mode")
    if out.suffix.lower() == ".gif":
        from PIL import Image

        images = [Image.fromarray(f) for f in frames]
        atomic_write(out, lambda p: images[0].save(p, format="GIF", save_all=True, append_images=images[1:],
                                                  duration=80, loop=0))
    else:
        try:
            import imageio.v2 as imageio
        except ImportError:
            raise CliError("--record .mp4 needs imageio[ffmpeg] (pip install 'imageio[ffmpeg]'); "
                           "or record a .gif") from None
        atomic_write(out, lambda p: imageio.mimsave(p, frames, fps=12, format="FFMPEG"))
    return out


def cmd_evaluate(args: argparse.Namespace) -> int:
    """Score a trained model on whole env episodes (another N than it was trained on works: transfer)."""
    _threads(args.threads)
    algo_class(args.algo)
    path = _resolve_model(args)
    env_kwargs = _env_kwargs(args, path)
    model = load_model(args.algo.lower(), path, device=args.device)
    if args.record:
        out = _record(model, args, env_kwargs, Path(args.record))
        print(f"video: {out} ({args.n_episodes} episode{'s' if args.n_episodes > 1 else ''} of {args.env})")
        if not args.score_too:
            return 0
    if args.render:
        from .wrappers import make_vec_env

        env = make_vec_env(args.env, n_envs=1, seed=EVAL_SEED + args.seed, render_mode="human", **env_kwargs)
        try:
            fit_to_env(model, env)
            scores = episode_scores(model, env, args.n_episodes, deterministic=args.deterministic)
        finally:
            env.close()
    else:
        scores = score(model, args.env, args.n_episodes, deterministic=args.deterministic, **env_kwargs)
    print(f"{args.algo} {path} on {args.env}: score {scores.mean():.2f} ± {confidence_interval(scores):.2f} "
          f"(95% CI, {len(scores)} episodes, {'deterministic' if args.deterministic else 'stochastic'})", flush=True)
    return 0


def cmd_record(args: argparse.Namespace) -> int:
    """``record-video``: ``enjoy --record`` with a default output in the run folder."""
    if not args.record:
        path = _resolve_model(args)
        args.record = str(path.parent / "videos" / f"{args.env}-{path.stem}.gif")
    args.score_too = False
    return cmd_evaluate(args)


def cmd_plot(args: argparse.Namespace) -> int:
    """Learning curves (mean and 95% band over seeds) and the final-score table, markdown and CSV."""
    from .plotting import collect, final_table, plot_curves, write_table

    folders = [Path(f) for f in args.log_folder]
    per_algo = collect(folders, args.env, [a.lower() for a in args.algo] if args.algo else None)
    out = Path(args.output) if args.output else folders[0] / f"{args.env}_curves.png"
    lines = {}
    if args.random_episodes > 0:
        from .wrappers import make_vec_env

        env = make_vec_env(args.env, n_envs=1)
        lines["random"] = float(score(RandomAgent(env.action_space, 0), args.env, args.random_episodes,
                                      deterministic=False).mean())
        env.close()
    png = plot_curves(per_algo, args.env, out, lines)
    rows = final_table(per_algo)
    md, csv_path = write_table(rows, out.with_suffix(""), args.env)
    print(md.read_text(), end="")
    print(f"figure: {png}\ntable:  {md}, {csv_path}", flush=True)
    return 0


def cmd_tune(args: argparse.Namespace) -> int:
    """optuna on the zoo entry; workers join one study through ``--storage``."""
    from .tuning import tune

    _threads(args.threads)
    algo_class(args.algo)
    spec = _spec(args, eval_freq=1, final_episodes=0, tensorboard_log=None, verbose=args.verbose)
    res = tune(spec, args.n_trials, args.storage, args.study_name, args.n_jobs, args.sampler, args.pruner,
               args.n_evaluations, args.n_startup_trials, args.timeout, args.sampler_seed,
               command=shlex.join(["sb3-magac", *sys.argv[1:]]))
    print(f"study {res['study']} on {res['storage']}: {res['trials']} trials {res['states']}")
    if res.get("best_yml"):
        print(f"best: {res['best_value']:.2f} with {res['best_params']}\nbest entry: {res['best_yml']}")
    print(f"trials: {res['trials_csv']}", flush=True)
    return 0


def _positive(text: str) -> int:
    """A whole number of at least 1."""
    if text.isdigit() and int(text) > 0:
        return int(text)
    raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")


def _budget(text: str) -> int:
    """``paper`` (5000 episodes) or a number of episodes."""
    from .benchmark import PAPER_EPISODES

    if text == "paper":
        return PAPER_EPISODES
    try:
        return _positive(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"--budget must be 'paper' or a number of episodes, got {text!r}") from None


def cmd_benchmark(args: argparse.Namespace) -> int:
    """The grid of algorithms x env ids x seeds, from a shared queue; then Table 2 and the figures."""
    from .benchmark import BenchmarkSpec, benchmark, open_queue, transfer_spec, withdraw

    _threads(args.threads)
    envs = args.envs or ["cover-3", "formation-3", "tag-3v1"]
    spec = BenchmarkSpec(algos=[a.lower() for a in args.algos], envs=envs, seeds=args.seeds,
                         episodes=args.budget, log_folder=Path(args.log_folder), eval_episodes=args.eval_episodes,
                         curve_evals=args.curve_evals, curve_episodes=args.curve_episodes,
                         checkpoints=args.checkpoints, storage=args.storage, study_name=args.study_name,
                         heartbeat=args.heartbeat, max_runs=args.max_runs,
                         env_kwargs=parse_overrides(args.env_kwargs, "--env-kwargs"),
                         params=parse_overrides(args.hyperparams, "-params"), device=args.device)
    if args.transfer:
        spec = transfer_spec(spec, args.envs)
    if args.withdraw:
        storage, study = open_queue(spec)
        withdrawn, running = withdraw(study, spec)
        print(f"benchmark on {storage}: {len(withdrawn)} queued runs withdrawn"
              + "".join(f"\n  withdrawn: {key}" for key in withdrawn)
              + "".join(f"\n  running, left alone (stop its worker to stop it): {key}" for key in running)
              + ("\na later benchmark whose grid holds a withdrawn run queues it again" if withdrawn else ""))
        return 0
    worker_argv = None
    if args.workers > 1:
        argv = list(sys.argv[1:])
        i = argv.index("--workers") if "--workers" in argv else -1
        if i >= 0:
            del argv[i:i + 2]
        worker_argv = [sys.executable, "-m", "sb3_magac", *argv, "--worker"]
    res = benchmark(spec, args.workers, args.worker, worker_argv, args.report)
    if res["resumed_first"]:
        print(f"benchmark: {len(res['resumed_first'])} runs with a checkpoint queued ahead of the rest: "
              + ", ".join(res["resumed_first"]))
    worked = res["worked"]
    print(f"benchmark on {res['storage']}: {res['added']} runs queued now, {worked.trained} trained by this worker"
          + (f", {worked.found} found finished" if worked.found else "")
          + (f", {worked.failed} failed (see above; re-running the command queues them again)"
             if worked.failed else ""))
    if "table" in res:
        print(Path(res["table"]).read_text(), end="")
        print(f"table:   {res['table']}, {res['csv']}\nfigures: {', '.join(str(p) for p in res['figures'])}")
    if "transfer" in res:
        print(Path(res["transfer"]).read_text(), end="")
        print(f"transfer: {res['transfer']}, {res['transfer_csv']}")
    return 1 if res["failed_workers"] or worked.failed else 0


def cmd_demo(args: argparse.Namespace) -> int:
    """Train MAGAC on the default scenario, save the zip, print its score beside random, plot."""
    from .wrappers import make_vec_env

    _threads(args.threads)
    env = make_vec_env(args.env)
    n_agents, action_space = int(env.num_agents), env.action_space
    env.close()
    params = {**DEMO_PARAMS, "n_timesteps": args.env_steps * n_agents, "n_envs": args.n_envs}
    progress = sys.stdout.isatty() if args.progress is None else args.progress
    spec = TrainSpec(algo="magac", env_id=args.env, log_folder=Path(args.out), seed=args.seed, params=params,
                     eval_freq=args.env_steps * n_agents // 5, eval_episodes=20, final_episodes=args.eval_episodes,
                     progress_bar=progress, argv=["sb3-magac", *sys.argv[1:]])
    t0 = time.time()
    res = train_run(spec)
    rand = score(RandomAgent(action_space, args.seed), args.env, args.eval_episodes, deterministic=False)
    run_dir = Path(res["run_dir"])
    png = plot_monitor(run_dir / "monitor.csv", run_dir / "learning_curve.png", f"MAGAC on {args.env}",
                       {"random": float(rand.mean()), "final (deterministic)": res["score"]})
    print(f"model:   {res['model']}\n"
          f"score:   {res['score']:.1f} ± {res['score_ci']:.1f} (95% CI, {args.eval_episodes} episodes)\n"
          f"random:  {rand.mean():.1f} ± {confidence_interval(rand):.1f}\n"
          f"curve:   {png}\n"
          f"time:    {time.time() - t0:.0f} s", flush=True)
    return 0


def _common(p: argparse.ArgumentParser, env_default: str = "cover-3") -> None:
    p.add_argument("--algo", default="magac", help="magac, sac, ... (the zoo's file name)")
    p.add_argument("--env", default=env_default, help="env id: cover-N, formation-N, tag-PvQ, or an mpe2 module")
    p.add_argument("-f", "--log-folder", default="logs", help="the logs folder (rl-zoo layout)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--env-kwargs", nargs="+", metavar="KEY:VALUE", help="env keyword arguments (YAML values)")
    p.add_argument("--device", default="auto", help="torch device: auto, cpu, cuda")
    p.add_argument("--threads", type=int, default=1, help="torch threads (1 is fastest for these small nets)")


def _model_args(p: argparse.ArgumentParser, n_episodes: int) -> None:
    p.add_argument("--exp-id", type=int, default=0, help="the run's id (0: the latest)")
    p.add_argument("--train-env", help="the env id the model was trained on, if not --env (transfer)")
    p.add_argument("--model", help="a model zip to load instead of a run folder's")
    group = p.add_mutually_exclusive_group()
    group.add_argument("--load-best", action="store_true", help="load best_model.zip")
    group.add_argument("--load-checkpoint", type=int, metavar="K", help="load rl_model_<K>_steps.zip")
    p.add_argument("--n-episodes", type=int, default=n_episodes, help="whole env episodes")
    p.add_argument("--deterministic", action=argparse.BooleanOptionalAction, default=True,
                   help="the actor's mean action (default) or samples (--no-deterministic)")
    p.add_argument("--record", metavar="OUT.gif|OUT.mp4", help="record a headless video (rgb_array)")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="sb3-magac", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)

    train = sub.add_parser("train", help="train an agent into the logs folder")
    _common(train)
    train.add_argument("-n", "--n-timesteps", type=int, default=-1, help="budget in agent-steps (default: zoo)")
    train.add_argument("--n-envs", type=int, help="env copies (default: zoo)")
    train.add_argument("--eval-freq", type=int, default=10_000, help="evaluate every F agent-steps (<=0: never)")
    train.add_argument("--eval-episodes", type=int, default=20, help="whole episodes per evaluation")
    train.add_argument("--final-episodes", type=int, default=200, help="episodes scored at the end (0: none)")
    train.add_argument("--save-freq", type=int, default=-1, help="checkpoint every F agent-steps")
    train.add_argument("--save-replay-buffer", action="store_true")
    train.add_argument("-params", "--hyperparams", nargs="+", metavar="KEY:VALUE", help="override zoo keys")
    train.add_argument("-tb", "--tensorboard-log", help="tensorboard folder (default: the run folder)")
    train.add_argument("--no-tensorboard", action="store_true")
    train.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                       help="progress bar (default: when stdout is a terminal)")
    train.add_argument("-i", "--trained-agent", help="continue training this model zip")
    train.add_argument("--verbose", type=int, default=1)
    train.set_defaults(func=cmd_train, argv=None)

    for name, n_episodes, helptext in (("evaluate", 100, "score a trained agent"),
                                       ("enjoy", 10, "watch (--render) or record a trained agent")):
        p = sub.add_parser(name, help=helptext)
        _common(p)
        _model_args(p, n_episodes)
        p.add_argument("--render", action="store_true", help="render on screen (needs a display)")
        p.set_defaults(func=cmd_evaluate, score_too=True)

    rec = sub.add_parser("record-video", help="record a trained agent headless (GIF or MP4)")
    _common(rec)
    _model_args(rec, 1)
    rec.add_argument("-o", "--output", dest="record", help="the video file (default: <run>/videos/<env>.gif)")
    rec.set_defaults(func=cmd_record, render=False)

    plot = sub.add_parser("plot", help="learning curves over seeds and the final-score table")
    plot.add_argument("-f", "--log-folder", nargs="+", default=["logs"], help="one or more logs folders")
    plot.add_argument("--env", default="cover-3")
    plot.add_argument("--algo", nargs="+", help="algorithms to show (default: all found)")
    plot.add_argument("-o", "--output", help="the PNG (default: <log_folder>/<env>_curves.png); .md/.csv beside")
    plot.add_argument("--random-episodes", type=int, default=100, help="episodes for the random line (0: none)")
    plot.set_defaults(func=cmd_plot)

    tune = sub.add_parser("tune", help="optuna hyperparameter search (workers share --storage)")
    _common(tune)
    tune.add_argument("--n-trials", type=int, default=10, help="trials run by this process")
    tune.add_argument("--storage", help="optuna storage URL (default: sqlite in the logs folder)")
    tune.add_argument("--study-name", help="default: <algo>-<env>")
    tune.add_argument("--n-jobs", type=int, default=1, help="trials in parallel threads of this process")
    tune.add_argument("--sampler", default="tpe", help="tpe or random")
    tune.add_argument("--pruner", default="median", help="median or none")
    tune.add_argument("--n-startup-trials", type=int, default=5)
    tune.add_argument("--n-evaluations", type=int, default=4, help="evaluations per trial (pruning points)")
    tune.add_argument("--eval-episodes", type=int, default=50)
    tune.add_argument("-n", "--n-timesteps", type=int, default=-1, help="budget per trial (default: zoo)")
    tune.add_argument("--n-envs", type=int)
    tune.add_argument("-params", "--hyperparams", nargs="+", metavar="KEY:VALUE", help="fixed overrides")
    tune.add_argument("--timeout", type=float, help="seconds")
    tune.add_argument("--sampler-seed", type=int)
    tune.add_argument("--verbose", type=int, default=0)
    tune.set_defaults(func=cmd_tune)

    bench = sub.add_parser("benchmark", help="algorithms x envs x seeds from a shared queue; Table 2 and figures")
    bench.add_argument("--algos", nargs="+", default=["magac", "magac-dd", "masac", "maac", "maddpg", "sac"])
    bench.add_argument("--envs", nargs="+", help="env ids (default: cover-3 formation-3 tag-3v1)")
    bench.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    bench.add_argument("--budget", type=_budget, default="paper", help="'paper' (5000 episodes) or episodes")
    bench.add_argument("-f", "--log-folder", default="logs/benchmark")
    bench.add_argument("--eval-episodes", type=int, default=1000, help="final episodes per run (the paper: 1000)")
    bench.add_argument("--curve-evals", type=int, default=10, help="evaluations per run for the curves")
    bench.add_argument("--curve-episodes", type=int, default=20)
    bench.add_argument("--checkpoints", type=int, default=5, help="resume points per run")
    bench.add_argument("--storage", help="optuna storage URL (default: sqlite in the logs folder)")
    bench.add_argument("--study-name", default="benchmark")
    bench.add_argument("--heartbeat", type=int, default=30, help="seconds; dead workers' runs return after 4")
    bench.add_argument("--workers", type=int, default=1,
                       help="worker processes on this machine; 0: only queue the grid (for --worker processes)")
    bench.add_argument("--worker", action="store_true", help="only work on the queue (another machine)")
    bench.add_argument("--max-runs", type=_positive,
                       help="each worker stops after training this many runs (between runs; finished ones found "
                            "in the folder do not count)")
    bench.add_argument("--report", action="store_true", help="only write the tables from the finished runs")
    bench.add_argument("--withdraw", action="store_true",
                       help="take the grid's queued runs off the queue (running ones are left alone)")
    bench.add_argument("--transfer", action="store_true",
                       help="MAGAC on cover/formation-{3,5,10} with fixed-size observations; the N=3 models "
                            "run untouched at every N (logs in <log_folder>/transfer)")
    bench.add_argument("--env-kwargs", nargs="+", metavar="KEY:VALUE")
    bench.add_argument("-params", "--hyperparams", nargs="+", metavar="KEY:VALUE",
                       help="overrides of every run's zoo entry (e.g. learning_rate:lin_0.001); part of the "
                            "queue's run settings")
    bench.add_argument("--device", default="auto")
    bench.add_argument("--threads", type=int, default=1)
    bench.set_defaults(func=cmd_benchmark)

    demo = sub.add_parser("demo", help="a short MAGAC run on cover-3: model zip, score, learning curve")
    demo.add_argument("--env", default="cover-3")
    demo.add_argument("--env-steps", type=int, default=25_000)
    demo.add_argument("--n-envs", type=int, default=1)
    demo.add_argument("--seed", type=int, default=0)
    demo.add_argument("--eval-episodes", type=int, default=200)
    demo.add_argument("--out", default="demo-run")
    demo.add_argument("--threads", type=int, default=1)
    demo.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None)
    demo.set_defaults(func=cmd_demo)
    return parser


PACKAGE_DIR = Path(__file__).resolve().parent
_python_format = warnings.formatwarning


def format_warning(message: Warning | str, category: type[Warning], filename: str, lineno: int,
                   line: str | None = None) -> str:
    """The package's own warnings as one line, as its errors are (``sb3-magac: warning: ...``); any other
    library's in Python's format, with its source line."""
    if Path(filename).resolve().is_relative_to(PACKAGE_DIR):
        return f"sb3-magac: warning: {message}\n"
    return _python_format(message, category, filename, lineno, line)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    warnings.formatwarning = format_warning
    try:
        with stop_signals():  # kill (SIGTERM) stops as Ctrl-C does: the model, or a checkpoint, is saved
            return args.func(args)
    except (ZooError, CliError, ValueError, TypeError, FileNotFoundError, ImportError) as err:
        message = str(err).splitlines()[0] if str(err) else type(err).__name__
        print(f"sb3-magac: error: {message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as err:
        print(f"sb3-magac: interrupted{f' ({err})' if isinstance(err, Stopped) else ''}", file=sys.stderr)
        return exit_status(err)
    finally:
        warnings.formatwarning = _python_format


if __name__ == "__main__":
    sys.exit(main())
