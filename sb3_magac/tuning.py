"""``sb3-magac tune``: optuna over the zoo entry, with pruning on intermediate evaluations.

Any number of ``tune`` processes, on any number of machines, share one study through its storage: the
default is an SQLite file in the logs folder (processes on one machine); a PostgreSQL URL
(``postgresql://user:pass@host/db``, needs ``psycopg``: the ``tune`` extra) is shared across machines.
Trials send a heartbeat; a trial whose worker died is marked failed and re-queued once by the next
worker, so no trial is lost.

Each trial trains one run into ``<log_folder>/<algo>/tune_<study>/trial_<n>/`` (rl-zoo's layout) with the
sampled hyperparameters merged onto the zoo entry, reports its evaluations to the pruner, and returns the
mean score of its last evaluation.
"""

from __future__ import annotations

import contextlib
import csv
import logging
import os
import time
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import yaml

from .experiment import DEFAULT_TIMESTEPS, TrainSpec, resolve_config, train_run
from .hyperparams import ZooError, algo_class, dump_entry
from .wrappers import make_vec_env


class _NoStopTraceback(logging.Filter):
    """optuna logs a failed trial with its traceback. For a stopped worker (Ctrl-C, kill) and for a user
    error (a ``ValueError``, which ``tune`` and ``benchmark`` have said in one line) that is forty lines of
    noise: keep optuna's one-line warning and drop the traceback. Other errors keep it (a bug's trace)."""

    def filter(self, record: logging.LogRecord) -> bool:
        if record.exc_info and isinstance(record.exc_info[1], (KeyboardInterrupt, ValueError)):
            record.exc_info, record.exc_text = None, None
        return True


def _optuna() -> Any:
    """optuna, its INFO lines off (no "A new study created ..." in every process) and a stop's traceback too."""
    try:
        import optuna
    except ImportError:
        raise ImportError("tune needs optuna: pip install 'sb3-magac[tune]'") from None
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    optimize = logging.getLogger("optuna.study._optimize")  # where optuna logs a failed trial
    if not any(isinstance(f, _NoStopTraceback) for f in optimize.filters):
        optimize.addFilter(_NoStopTraceback())
    return optuna


def _sac_knobs(trial: Any, batch_sizes: list[int]) -> dict[str, Any]:
    """The SAC update's knobs, shared by every sampler here."""
    return {
        "learning_rate": trial.suggest_float("learning_rate", 3e-4, 3e-3, log=True),
        "gamma": trial.suggest_categorical("gamma", [0.9, 0.95, 0.99]),
        "batch_size": trial.suggest_categorical("batch_size", batch_sizes),
        "tau": trial.suggest_categorical("tau", [0.005, 0.01, 0.02]),
        "ent_coef": trial.suggest_categorical("ent_coef", ["auto", 0.005, 0.01, 0.02, 0.05]),
    }


def sample_magac(trial: Any) -> dict[str, Any]:
    """MAGAC's search space: the SAC update's knobs, the graph's depth and width, the reward split."""
    hidden = trial.suggest_categorical("hidden_dim", [64, 128])
    return {**_sac_knobs(trial, [64, 128, 256]),
            "global_reward": trial.suggest_categorical("global_reward", ["team", "reward"]),
            "policy_kwargs": {"hidden_dim": hidden, "net_arch": [hidden, hidden],
                              "n_graph_layers": trial.suggest_categorical("n_graph_layers", [0, 1, 3])}}


def sample_masac(trial: Any) -> dict[str, Any]:
    """MASAC's: MAGAC's without the graph depth."""
    hidden = trial.suggest_categorical("hidden_dim", [64, 128])
    return {**_sac_knobs(trial, [64, 128, 256]),
            "global_reward": trial.suggest_categorical("global_reward", ["team", "reward"]),
            "policy_kwargs": {"hidden_dim": hidden, "net_arch": [hidden, hidden]}}


def sample_sac(trial: Any) -> dict[str, Any]:
    """SB3 SAC's search space (as rl-zoo's, narrowed to what fits a CPU budget); batches count agent rows."""
    width = trial.suggest_categorical("net_width", [64, 128, 256])
    return {**_sac_knobs(trial, [128, 256, 512]), "policy_kwargs": {"net_arch": [width, width]}}


SAMPLERS: dict[str, Callable[[Any], dict[str, Any]]] = {
    "magac": sample_magac, "magac-dd": sample_magac, "masac": sample_masac, "sac": sample_sac}


def default_storage(log_folder: Path) -> str:
    """The embedded default: ``sqlite:///<log_folder>/tune.db`` (the folder is made when it is opened)."""
    return f"sqlite:///{Path(log_folder).resolve() / 'tune.db'}"


@contextlib.contextmanager
def heartbeat_api() -> Iterator[None]:
    """optuna's heartbeat functions, without their "experimental" warnings."""
    optuna = _optuna()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        yield


def open_storage(url: str, heartbeat: int = 30, retries: int = 5) -> Any:
    """An optuna RDB storage with heartbeats (dead workers' trials are re-queued once).

    Two processes creating the tables of a new database at once can collide; creation is retried.
    """
    optuna = _optuna()
    if url.startswith("sqlite:///"):  # a file beside the runs: its folder may not exist yet
        Path(url.removeprefix("sqlite:///")).parent.mkdir(parents=True, exist_ok=True)
    engine_kwargs = {"connect_args": {"timeout": 60}} if url.startswith("sqlite") else {"pool_pre_ping": True}
    for attempt in range(retries):
        try:
            with heartbeat_api():
                retry = getattr(optuna.storages, "RetryHeartbeatStaleTrialCallback", None)
                callback = ({"heartbeat_stale_trial_callback": retry(max_retry=1)} if retry is not None else
                            {"failed_trial_callback": optuna.storages.RetryFailedTrialCallback(max_retry=1)})
                return optuna.storages.RDBStorage(url, engine_kwargs=engine_kwargs, heartbeat_interval=heartbeat,
                                                  grace_period=4 * heartbeat, **callback)
        except ImportError as err:
            raise ImportError(f"storage {url.split(':')[0]} needs a driver: {err} "
                              f"(for PostgreSQL: pip install 'psycopg[binary]')") from None
        except Exception as err:  # noqa: BLE001 - a table-creation race or an unreachable server
            if attempt == retries - 1:
                raise ValueError(f"cannot open optuna storage {url!r}: {type(err).__name__}: "
                                 f"{str(err).splitlines()[0]}") from None
            time.sleep(0.5 + attempt)
    raise AssertionError("unreachable")


def make_study(storage_url: str, study_name: str, sampler: str = "tpe", pruner: str = "median",
               n_startup_trials: int = 5, n_evaluations: int = 4, seed: int | None = None,
               heartbeat: int = 30) -> Any:
    """Create or join the study ``study_name`` on ``storage_url`` (maximizing the score)."""
    optuna = _optuna()
    samplers = {"tpe": lambda: optuna.samplers.TPESampler(n_startup_trials=n_startup_trials, seed=seed),
                "random": lambda: optuna.samplers.RandomSampler(seed=seed)}
    pruners = {"median": lambda: optuna.pruners.MedianPruner(n_startup_trials=n_startup_trials,
                                                             n_warmup_steps=max(1, n_evaluations // 3)),
               "none": lambda: optuna.pruners.NopPruner()}
    if sampler not in samplers:
        raise ValueError(f"unknown sampler {sampler!r}; use one of {', '.join(samplers)}")
    if pruner not in pruners:
        raise ValueError(f"unknown pruner {pruner!r}; use one of {', '.join(pruners)}")
    return optuna.create_study(study_name=study_name, storage=open_storage(storage_url, heartbeat),
                               sampler=samplers[sampler](),
                               pruner=pruners[pruner](), direction="maximize", load_if_exists=True)


def sampler_of(algo: str) -> Callable[[Any], dict[str, Any]]:
    """The hyperparameter sampler of ``algo``, or a ``ZooError`` naming the algorithms that have one."""
    sample = SAMPLERS.get(algo)
    if sample is None:
        raise ZooError(f"no tuning sampler for {algo!r}; algorithms with one: {', '.join(SAMPLERS)}")
    return sample


def objective(spec: TrainSpec, n_evaluations: int, study_dir: Path,
              command: str = "sb3-magac tune") -> Callable[[Any], float]:
    """The trial function: sample, train with evaluations reported to the pruner, return the last score.
    Each trial records its config and the ``command`` that ran it (``best.yml`` names the best one's)."""
    optuna = _optuna()
    sample = sampler_of(spec.algo)

    def run(trial: Any) -> float:
        from .hyperparams import merge

        params = merge(spec.params, sample(trial))
        config = resolve_config(spec.algo, spec.env_id, params, spec.env_kwargs)
        n_timesteps = int(config.get("n_timesteps", DEFAULT_TIMESTEPS))
        trial.set_user_attr("config", config)
        trial.set_user_attr("worker", f"{os.uname().nodename}:{os.getpid()}")
        trial.set_user_attr("command", command)
        trial_spec = TrainSpec(**{**vars(spec), "params": params, "seed": spec.seed + trial.number,
                                  "eval_freq": max(1, n_timesteps // n_evaluations), "final_episodes": 0,
                                  "save_freq": -1, "progress_bar": False, "args": None})
        last: list[float] = []

        def on_eval(step: int, mean: float) -> bool:
            last.append(mean)
            trial.report(mean, step=len(last))
            return not trial.should_prune()

        run_dir = study_dir / f"trial_{trial.number}"
        run_dir.mkdir(parents=True, exist_ok=True)
        train_run(trial_spec, on_eval=on_eval, run_dir=run_dir)
        if not last:
            raise ValueError(f"trial {trial.number} ran no evaluation: n_timesteps {n_timesteps} is too small")
        if trial.should_prune():
            raise optuna.TrialPruned()
        return last[-1]

    return run


def write_report(study: Any, study_dir: Path, algo: str, env_id: str, command: str) -> tuple[Path, Path | None]:
    """``trials.csv`` (every trial) and ``best.yml`` (the best config as a zoo entry, with its provenance)."""
    states = study.trials
    keys = sorted({k for t in states for k in t.params})
    csv_path = study_dir / "trials.csv"
    with csv_path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["number", "state", "value", *keys, "n_timesteps", "worker"])
        for t in states:
            writer.writerow([t.number, t.state.name, t.value, *(t.params.get(k) for k in keys),
                             t.user_attrs.get("config", {}).get("n_timesteps", ""), t.user_attrs.get("worker", "")])
    done = [t for t in states if t.state.name == "COMPLETE"]
    if not done:
        return csv_path, None
    best = max(done, key=lambda t: t.value)
    best_path = study_dir / "best.yml"
    header = (f"# {algo} on {env_id}: best of {len(done)} complete trials ({len(states)} in all) of optuna study "
              f"{study.study_name!r}: trial {best.number}, last-evaluation score {best.value:.2f}\n"
              f"# obtained by: {best.user_attrs.get('command', command)}\n")
    best_path.write_text(header + dump_entry({env_id: best.user_attrs["config"]}))
    return csv_path, best_path


def check_study_settings(study: Any, storage: str, settings: dict[str, Any]) -> None:
    """One study, one search: the first ``tune`` records its fixed settings (``-n``, ``-params``,
    ``--env-kwargs``, ``--n-evaluations``, ``--eval-episodes``); a later one with others is refused, so
    trials of different budgets are never ranked together."""
    had = study.user_attrs.get("settings")
    if had is None:
        study.set_user_attr("settings", settings)
        return
    if had != settings:
        diff = next((k, had.get(k), settings.get(k)) for k in settings if had.get(k) != settings.get(k))
        raise ValueError(f"study {study.study_name!r} at {storage} was run with other settings ({diff[0]}: there "
                         f"{diff[1]}, here {diff[2]}): give this command the study's -n, -params, --env-kwargs, "
                         "--n-evaluations and --eval-episodes, or start another study (--study-name)")


def tune(spec: TrainSpec, n_trials: int, storage: str | None = None, study_name: str | None = None,
         n_jobs: int = 1, sampler: str = "tpe", pruner: str = "median", n_evaluations: int = 4,
         n_startup_trials: int = 5, timeout: float | None = None, sampler_seed: int | None = None,
         command: str = "sb3-magac tune") -> dict[str, Any]:
    """Run ``n_trials`` trials in this process (``n_jobs`` threads) on the shared study; report it."""
    _optuna()  # optuna installed, quiet (before any study)
    algo_class(spec.algo)
    sampler_of(spec.algo)  # before a study exists
    config = resolve_config(spec.algo, spec.env_id, spec.params, spec.env_kwargs)  # bad keys fail before any trial
    make_vec_env(spec.env_id, **config.get("env_kwargs", {})).close()  # so does an unknown env id or env kwarg
    storage = storage or default_storage(spec.log_folder)
    study_name = study_name or f"{spec.algo}-{spec.env_id}"
    study = make_study(storage, study_name, sampler, pruner, n_startup_trials, n_evaluations, sampler_seed)
    check_study_settings(study, storage, {"params": spec.params, "env_kwargs": spec.env_kwargs,
                                          "n_evaluations": n_evaluations, "eval_episodes": spec.eval_episodes})
    study_dir = Path(spec.log_folder) / spec.algo / f"tune_{study_name}"
    study_dir.mkdir(parents=True, exist_ok=True)

    def log(study: Any, trial: Any) -> None:
        value = "" if trial.value is None else f" score {trial.value:.2f}"
        best = ""
        with contextlib.suppress(ValueError):
            best = f"  (best so far: trial {study.best_trial.number}, {study.best_value:.2f})"
        print(f"trial {trial.number}: {trial.state.name.lower()}{value}{best}", flush=True)

    study.optimize(objective(spec, n_evaluations, study_dir, command), n_trials=n_trials, n_jobs=n_jobs,
                   timeout=timeout, callbacks=[log], catch=(ValueError,))
    csv_path, best_path = write_report(study, study_dir, spec.algo, spec.env_id, command)
    counts: dict[str, int] = {}
    for t in study.trials:
        counts[t.state.name] = counts.get(t.state.name, 0) + 1
    out = {"study": study_name, "storage": storage, "trials": len(study.trials), "states": counts,
           "trials_csv": str(csv_path), "best_yml": str(best_path) if best_path else None}
    if best_path is not None:
        out.update(best_value=study.best_value, best_params=study.best_params,
                   best_entry=yaml.safe_load(best_path.read_text()))
    return out
