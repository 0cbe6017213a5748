"""What each ``sb3-magac`` sub-command does (:mod:`sb3_magac.cli` parses the flags and calls one of these):
train, evaluate / enjoy, record-video, plot, tune, benchmark and demo. Each takes the parsed flags and
returns the exit code; a user error raises (``CliError``, ``ZooError``, ``ValueError``, ...), which the
command line turns into one line on stderr and exit code 2."""

from __future__ import annotations

import argparse
import os
import shlex
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import torch as th

from .common.evaluation import confidence_interval, episode_scores, score_text
from .experiment import RandomAgent, TrainSpec, fit_to_env, score, train_run
from .hyperparams import algo_class, parse_overrides
from .plotting import plot_monitor
from .runs import EVAL_SEED, atomic_write, find_run_dir, load_model, model_path, saved_env_kwargs

if TYPE_CHECKING:
    from .benchmark import BenchmarkSpec

# benchmark's default grid (with --transfer: magac alone)
BENCHMARK_ALGOS = ["magac", "magac-dd", "masac", "maac", "maddpg", "sac"]
BENCHMARK_ENVS = ["cover-3", "formation-3", "tag-3v1"]
BENCHMARK_SEEDS = [0, 1, 2]
# the fastest-learning cover-3 setting measured (docs/results.md), as in tests/test_learning.py; applied on top
# of the zoo's cover-3 entry (mappings merge key by key), so the critic keys pin the fast H=64 mean critic
DEMO_PARAMS = {"gamma": 0.95, "global_reward": "reward", "n_envs": 1,
               "policy_kwargs": {"hidden_dim": 64, "net_arch": [64, 64], "n_graph_layers": 0, "encoder_mode": "critic",
                                 "critic_aggregation": "mean", "critic_graph_layers": 1}}


class CliError(ValueError):
    """A user error found by the command line itself."""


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
        if not Path(args.trained_agent + ".zip").is_file():  # as load(), the suffix is optional
            raise FileNotFoundError(f"-i: model file {args.trained_agent} not found")
        args.trained_agent += ".zip"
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
        line += f"  score: {score_text(res['score'], res['score_ci'], res['n_episodes'])}"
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
    saved = saved_env_kwargs(model)
    if saved:
        print(f"env kwargs of the training run ({model.parent / 'config.yml'}): {saved}", flush=True)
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
    if args.render and sys.platform.startswith("linux") and not (os.environ.get("DISPLAY")
                                                                 or os.environ.get("WAYLAND_DISPLAY")):
        raise CliError("--render opens a window and this session has no display (DISPLAY is not set); record "
                       "the episodes instead: --record run.gif (or sb3-magac record-video)")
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
    kind = "deterministic" if args.deterministic else "stochastic"
    print(f"{args.algo} {path} on {args.env}: score "
          f"{score_text(float(scores.mean()), confidence_interval(scores), len(scores), kind)}", flush=True)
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
    # not <env>_curves.png: that is the benchmark's figure of the same folder, with its own table beside
    out = Path(args.output) if args.output else folders[0] / f"{args.env}_plot.png"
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


def worker_args(argv: list[str]) -> list[str]:
    """A ``benchmark --workers K`` command's arguments for its K - 1 child workers: less ``--workers K`` (or
    ``--workers=K``), plus ``--worker``, so a child never starts children of its own."""
    out, skip = [], False
    for arg in argv:
        if skip or arg.startswith("--workers="):
            skip = False
            continue
        skip = arg == "--workers"
        if not skip:
            out.append(arg)
    return [*out, "--worker"]


def _runs(n: int, kind: str = "") -> str:
    """``"1 run"`` or ``"<n> runs"`` (``kind`` between the count and the noun), for the benchmark's messages."""
    return f"{n} {kind}run{'s' * (n != 1)}"


def _check_implied_grid(spec: BenchmarkSpec) -> None:
    """Refuse to add the default grid's runs, implied by a ``benchmark`` with no ``--algos`` / ``--envs`` /
    ``--seeds``, to a queue that has waiting or running runs: working a queue is ``--worker``, and the default
    grid's 54 runs (days of CPU at the paper's budget) would be taken after the queued ones. A queue that holds
    the default grid already (a bare ``benchmark`` run again, to resume it) adds nothing and is not refused."""
    from .benchmark import open_queue, pending_and_new

    storage, study = open_queue(spec)
    pending, new = pending_and_new(study, spec)
    if not (pending and new):
        return
    flags = f"--algos {' '.join(spec.algos)} --envs {' '.join(spec.envs)} --seeds {' '.join(map(str, spec.seeds))}"
    raise CliError(
        f"no --algos, --envs or --seeds given, so this would queue {_runs(len(new))} of the "
        f"default grid beside the {_runs(len(pending), 'waiting or running ')} in {storage} "
        f"({', '.join(pending[:3])}"
        f"{', ...' if len(pending) > 3 else ''}); nothing was queued: to work on that queue, start workers with "
        f"`sb3-magac benchmark -f {spec.log_folder} --worker` and its --budget and run settings; to queue the "
        f"default grid too, name it: {flags}")


def cmd_benchmark(args: argparse.Namespace) -> int:
    """The grid of algorithms x env ids x seeds, from a shared queue; then Table 2 and the figures."""
    from .benchmark import BenchmarkSpec, benchmark, open_queue, transfer_spec, withdraw

    _threads(args.threads)
    envs = args.envs or BENCHMARK_ENVS
    algos = [a.lower() for a in args.algos or BENCHMARK_ALGOS]
    implied = not (args.algos or args.envs or args.seeds)  # the default grid, named by no flag
    if args.transfer and args.algos and algos != ["magac"]:
        raise CliError(f"--transfer trains and transfers MAGAC only (no baseline runs at another N than it was "
                       f"trained on); drop --algos {' '.join(args.algos)}, or benchmark them without --transfer")
    spec = BenchmarkSpec(algos=algos, envs=envs, seeds=args.seeds or BENCHMARK_SEEDS,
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
    if implied and not (args.worker or args.report):
        _check_implied_grid(spec)
    worker_argv = None
    if args.workers > 1:
        worker_argv = [sys.executable, "-m", "sb3_magac", *worker_args(sys.argv[1:])]
    res = benchmark(spec, args.workers, args.worker, worker_argv, args.report)
    if res["resumed_first"]:
        print(f"benchmark: {len(res['resumed_first'])} runs with a checkpoint queued ahead of the rest: "
              + ", ".join(res["resumed_first"]))
    worked = res["worked"]
    if not args.report:  # --report opens no queue
        head = (f"benchmark worker on {res['storage']}:" if args.worker  # a worker queues nothing
                else f"benchmark on {res['storage']}: {_runs(res['added'])} queued now,")
        print(f"{head} {worked.trained} trained by this worker"
              + (f", {worked.found} found finished" if worked.found else "")
              + (f", {worked.failed} failed (see above; re-running the command queues them again)"
                 if worked.failed else ""))
    if args.worker and not res["queued_total"]:
        print(f"benchmark: the queue {spec.study_name!r} at {res['storage']} has never had a run: check -f, "
              "--storage and --study-name (a grid is queued by benchmark without --worker)", file=sys.stderr)
    if "table" in res:
        print(Path(res["table"]).read_text(), end="")
        print(f"table:   {res['table']}, {res['csv']}\nfigures: {', '.join(str(p) for p in res['figures'])}")
        if others := res.get("left_out"):
            print(f"benchmark: {spec.log_folder} also holds finished runs of these env ids that the table leaves out "
                  f"({', '.join(f'{algo}: {n}' for algo, n in others.items())}); name their algorithms and seeds "
                  "in --algos and --seeds (with --report, nothing is trained) for a table of them all")
        if stale := res.get("other_settings"):
            print("benchmark: the table holds runs trained with other settings than the zoo gives them now ("
                  + "; ".join(f"{where}: {_runs(n)}, {', '.join(keys)}"
                              for where, (n, keys) in stale.items())
                  + "): their scores stand as they ran; move their folders out of -f (or give another -f) to train "
                  "them with the zoo as it is", file=sys.stderr)
    if "transfer" in res:
        print(Path(res["transfer"]).read_text(), end="")
        print(f"transfer: {res['transfer']}, {res['transfer_csv']}")
    if res["failed_workers"]:
        print(f"benchmark: {res['failed_workers']} of its worker processes exited with an error or a stop (see "
              "above); re-running the command goes on with their runs", file=sys.stderr)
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
