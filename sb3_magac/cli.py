"""``sb3-magac`` (also ``python -m sb3_magac``): an rl-baselines3-zoo-like command line for multi-agent runs.

Sub-commands: ``train``, ``evaluate`` / ``enjoy``, ``record-video``, ``plot``, ``tune``, ``benchmark`` and ``demo`` (the
README's main job). Budgets and frequencies are SB3 timesteps = agent-steps. Errors a user can cause end in
one line on stderr and exit code 2; Ctrl-C saves the model and exits with 130.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

from .commands import (
    BENCHMARK_ALGOS,
    CliError,
    cmd_benchmark,
    cmd_demo,
    cmd_evaluate,
    cmd_plot,
    cmd_record,
    cmd_train,
    cmd_tune,
)
from .hyperparams import ZooError
from .stopping import Stopped, exit_status, stop_signals


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage block), exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _positive(text: str) -> int:
    """A whole number of at least 1."""
    if text.isdigit() and int(text) > 0:
        return int(text)
    raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")


def _folder(text: str) -> str:
    """A logs folder: it may not exist yet (it is made), but it may not be a file."""
    if Path(text).exists() and not Path(text).is_dir():
        raise argparse.ArgumentTypeError(f"{text} is a file, not a folder; give a logs folder (made if missing)")
    return text


def _steps(text: str) -> int:
    """A budget in agent-steps: a whole number >= 1, or -1 for the zoo's (``-n``'s default, as in rl-zoo)."""
    if text.strip() == "-1":
        return -1
    try:
        return _positive(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"expected agent-steps >= 1, got {text!r} (leave -n out for the zoo's "
                                         "budget)") from None


def _budget(text: str) -> int:
    """``paper`` (5000 episodes) or a number of episodes."""
    from .benchmark import PAPER_EPISODES

    if text == "paper":
        return PAPER_EPISODES
    try:
        return _positive(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"--budget must be 'paper' or a number of episodes, got {text!r}") from None


def _common(p: argparse.ArgumentParser, env_default: str = "cover-3") -> None:
    p.add_argument("--algo", default="magac", help="magac, sac, ... (the zoo's file name)")
    p.add_argument("--env", default=env_default, help="env id: cover-N, formation-N, tag-PvQ, or an mpe2 module")
    p.add_argument("-f", "--log-folder", type=_folder, default="logs", help="the logs folder (rl-zoo layout)")
    p.add_argument("--seed", type=int, default=0, help="random seed of the run or evaluation (default: 0)")
    p.add_argument("--env-kwargs", nargs="+", metavar="KEY:VALUE", help="env keyword arguments (YAML values)")
    _torch_args(p)


def _torch_args(p: argparse.ArgumentParser, device: bool = True) -> None:
    """``--device`` (unless ``device`` is False) and ``--threads``, as every verb that runs torch takes them."""
    if device:
        p.add_argument("--device", default="auto", help="torch device: auto, cpu, cuda")
    p.add_argument("--threads", type=int, default=1,
                   help="torch threads per process (default: 1, the fastest for these small nets)")


def _progress_arg(p: argparse.ArgumentParser) -> None:
    """``--progress / --no-progress``; None leaves the choice to whether stdout is a terminal."""
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bar (default: when stdout is a terminal)")


def _model_args(p: argparse.ArgumentParser, n_episodes: int) -> None:
    """The options of ``evaluate`` / ``enjoy`` / ``record-video``: which model to load and how long to run it."""
    p.add_argument("--exp-id", type=int, default=0, help="the run's id (0: the latest)")
    p.add_argument("--train-env", help="the env id the model was trained on, if not --env (transfer)")
    p.add_argument("--model", help="a model zip to load instead of a run folder's")
    group = p.add_mutually_exclusive_group()
    group.add_argument("--load-best", action="store_true", help="load best_model.zip")
    group.add_argument("--load-checkpoint", type=int, metavar="K", help="load rl_model_<K>_steps.zip")
    p.add_argument("--n-episodes", type=_positive, default=n_episodes, help="whole env episodes")
    p.add_argument("--deterministic", action=argparse.BooleanOptionalAction, default=True,
                   help="the actor's mean action (default) or samples (--no-deterministic)")
    p.add_argument("--record", metavar="OUT.gif|OUT.mp4", help="record a headless video (rgb_array)")


def build_parser() -> argparse.ArgumentParser:
    """The ``sb3-magac`` command line: one sub-command per job (train, evaluate, enjoy, plot, tune, benchmark, ...)."""
    parser = Parser(prog="sb3-magac", description=__doc__.splitlines()[0].replace("``", ""))
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)

    train = sub.add_parser("train", help="train an agent into the logs folder")
    _common(train)
    train.add_argument("-n", "--n-timesteps", type=_steps, default=-1, help="budget in agent-steps (default: zoo)")
    train.add_argument("--n-envs", type=_positive, help="env copies (default: zoo)")
    train.add_argument("--eval-freq", type=int, default=10_000, help="evaluate every F agent-steps (<=0: never)")
    train.add_argument("--eval-episodes", type=int, default=20, help="whole episodes per evaluation")
    train.add_argument("--final-episodes", type=int, default=200, help="episodes scored at the end (0: none)")
    train.add_argument("--save-freq", type=int, default=-1, help="checkpoint every F agent-steps")
    train.add_argument("--save-replay-buffer", action="store_true",
                       help="save the replay buffer with the model and its checkpoints (-i loads it to go on)")
    train.add_argument("-params", "--hyperparams", nargs="+", metavar="KEY:VALUE", help="override zoo keys")
    train.add_argument("-tb", "--tensorboard-log",
                       help="a tensorboard folder shared by runs: <DIR>/<env>/<algo>_<i> (default: the run folder)")
    train.add_argument("--no-tensorboard", action="store_true", help="write no tensorboard events")
    _progress_arg(train)
    train.add_argument("-i", "--trained-agent", help="continue training this model zip")
    train.add_argument("--verbose", type=int, default=1, help="SB3's verbosity: 0, 1 (default) or 2")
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
    rec.add_argument("-o", "--output", dest="record",
                     help="the video file (default: <run>/videos/<env>-<model file stem>.gif)")
    rec.set_defaults(func=cmd_record, render=False)

    plot = sub.add_parser("plot", help="learning curves over seeds and the final-score table")
    plot.add_argument("-f", "--log-folder", type=_folder, nargs="+", default=["logs"],
                      help="one or more logs folders")
    plot.add_argument("--env", default="cover-3", help="the env id whose runs to plot (default: cover-3)")
    plot.add_argument("--algo", nargs="+", help="algorithms to show (default: all found)")
    plot.add_argument("-o", "--output", help="the PNG (default: <log_folder>/<env>_plot.png); .md/.csv beside")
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
    tune.add_argument("--n-startup-trials", type=int, default=5,
                      help="random trials before the sampler and pruner start (default: 5)")
    tune.add_argument("--n-evaluations", type=int, default=4, help="evaluations per trial (pruning points)")
    tune.add_argument("--eval-episodes", type=int, default=50, help="whole episodes per evaluation (default: 50)")
    tune.add_argument("-n", "--n-timesteps", type=_steps, default=-1, help="budget per trial (default: zoo)")
    tune.add_argument("--n-envs", type=_positive, help="env copies per trial (default: zoo)")
    tune.add_argument("-params", "--hyperparams", nargs="+", metavar="KEY:VALUE", help="fixed overrides")
    tune.add_argument("--timeout", type=float, help="seconds")
    tune.add_argument("--sampler-seed", type=int, help="the sampler's seed (default: none, optuna draws one)")
    tune.add_argument("--verbose", type=int, default=0, help="the trials' SB3 verbosity (default: 0)")
    tune.set_defaults(func=cmd_tune)

    bench = sub.add_parser("benchmark", help="algorithms x envs x seeds from a shared queue; Table 2 and figures")
    bench.add_argument("--algos", nargs="+",
                       help=f"algorithms (default: {' '.join(BENCHMARK_ALGOS)}; with --transfer: magac)")
    bench.add_argument("--envs", nargs="+", help="env ids (default: cover-3 formation-3 tag-3v1)")
    bench.add_argument("--seeds", nargs="+", type=int,
                       help="seeds of each (algo, env) (default: 0 1 2)")
    bench.add_argument("--budget", type=_budget, default="paper",
                       help="'paper' (5000 episodes, the default) or training episodes per run")
    bench.add_argument("-f", "--log-folder", type=_folder, default="logs/benchmark",
                       help="runs, queue, tables and figures (default: logs/benchmark)")
    bench.add_argument("--eval-episodes", type=int, default=1000, help="final episodes per run (the paper: 1000)")
    bench.add_argument("--curve-evals", type=int, default=10, help="evaluations per run for the curves")
    bench.add_argument("--curve-episodes", type=int, default=20, help="episodes per curve evaluation (default: 20)")
    bench.add_argument("--checkpoints", type=int, default=5, help="resume points per run")
    bench.add_argument("--storage", help="optuna storage URL (default: sqlite in the logs folder)")
    bench.add_argument("--study-name", default="benchmark", help="the queue's name in --storage (default: benchmark)")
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
    bench.add_argument("--env-kwargs", nargs="+", metavar="KEY:VALUE",
                       help="env keyword arguments for every run (YAML values); part of the queue's run settings")
    bench.add_argument("-params", "--hyperparams", nargs="+", metavar="KEY:VALUE",
                       help="overrides of every run's zoo entry (e.g. learning_rate:lin_0.001); part of the "
                            "queue's run settings")
    _torch_args(bench)
    bench.set_defaults(func=cmd_benchmark)

    demo = sub.add_parser("demo", help="a short MAGAC run on cover-3: model zip, score, learning curve")
    demo.add_argument("--env", default="cover-3", help="env id (default: cover-3)")
    demo.add_argument("--env-steps", type=int, default=25_000, help="training env steps (default: 25000)")
    demo.add_argument("--n-envs", type=_positive, default=1, help="env copies (default: 1)")
    demo.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    demo.add_argument("--eval-episodes", type=int, default=200, help="episodes of the final score (default: 200)")
    demo.add_argument("--out", default="demo-run", help="the logs folder (default: demo-run)")
    _torch_args(demo, device=False)
    _progress_arg(demo)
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
    """Run one sub-command; a user error prints one line (``sb3-magac: error: ...``) and returns 2."""
    args = build_parser().parse_args(argv)
    warnings.formatwarning = format_warning
    try:
        with stop_signals():  # kill (SIGTERM) stops as Ctrl-C does: the model, or a checkpoint, is saved
            return args.func(args)
    except (ZooError, CliError, ValueError, TypeError, FileNotFoundError, NotADirectoryError, PermissionError,
            ImportError) as err:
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
