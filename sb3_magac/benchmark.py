"""``sb3-magac benchmark``: algorithms x env ids x seeds at one budget, then the paper's Table 2 and figures.

Each run is one job in a shared queue: an optuna study on the same storage as ``tune`` (the SQLite default
in the logs folder, or a PostgreSQL URL shared by machines). The first ``benchmark`` enqueues every run of
the grid that is not queued yet (one WAITING trial per ``algo|env|seed``); every worker, in this process,
in ``--workers`` subprocesses or on other machines (``--worker``), pops WAITING trials (optuna's atomic
WAITING -> RUNNING) until none is left. Trials send heartbeats: the run of a worker that died is marked
failed and re-queued once its heartbeat is stale, and the next worker resumes it from its last checkpoint
(model and replay buffer) in the same run folder. A worker stopped by Ctrl-C or ``kill`` (SIGTERM; a
``benchmark`` process passes it on to its ``--workers``) saves a checkpoint of the stop and puts its run
back on the queue at once. A run whose ``results.json`` exists is never trained
again, so a worker killed after finishing does not double-count it, and re-running the command skips
finished runs. ``--withdraw`` takes queued runs off the queue (``withdraw``). The table keeps one result per
run key. Each run trains its algorithm's zoo entry for the env id, with ``-params`` overrides (the same for
every run of the grid, checked against each algorithm before anything is queued) and ``--env-kwargs``; the
queue stores them with the budget, so a worker with other ones is refused.

Runs live in rl-zoo's layout at ``<log_folder>/<algo>/<env>_<seed + 1>/``; ``<log_folder>/benchmark.md`` /
``.csv`` hold Table 2 (mean final score over seeds, 95% CI over seeds, each seed scored on ``--eval-episodes``
whole episodes: the paper's 1000), and ``<log_folder>/<env>_curves.png`` the learning curves
(:mod:`sb3_magac.report`).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

from .experiment import TrainSpec, resolve_config, train_run
from .hyperparams import ZooError, algo_class, for_budget, hyperparams_for
from .runs import atomic_write, checkpoints
from .stopping import held
from .tuning import _optuna, default_storage, heartbeat_api, make_study

PAPER_EPISODES = 5000  # the paper: 5000 episodes of 25 steps per scenario
EPISODE_STEPS = 25


@dataclass
class BenchmarkSpec:
    """The grid, the budget and where it all goes."""

    algos: Sequence[str] = ("magac", "magac-dd", "masac", "maac", "maddpg", "sac")
    envs: Sequence[str] = ("cover-3", "formation-3", "tag-3v1")
    seeds: Sequence[int] = (0, 1, 2)
    episodes: int = PAPER_EPISODES  # training budget in episodes of 25 env steps
    log_folder: Path = Path("logs/benchmark")
    eval_episodes: int = 1000  # the paper's final evaluation
    curve_evals: int = 10  # periodic evaluations per run (the learning curve)
    curve_episodes: int = 20
    checkpoints: int = 5  # checkpoints per run (resume points)
    storage: str | None = None
    study_name: str = "benchmark"
    heartbeat: int = 30  # seconds; a run is re-queued 4 heartbeats after its worker went silent
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    params: dict[str, Any] = field(default_factory=dict)  # -params: overrides of every run's zoo entry
    device: str = "auto"
    transfer: bool = False  # fixed-size observations per family (FIXED_OBS), for the transfer table
    max_runs: int | None = None  # a worker stops after this many runs (None: when the queue is empty)


# --transfer: observations of one size for every N, so one model runs at any N (formation's already are)
FIXED_OBS: dict[str, dict[str, Any]] = {"cover": {"num_agent_neighbors": 2, "num_landmark_neighbors": 3},
                                        "formation": {}}
TRANSFER = {"cover-3": ("cover-3", "cover-5", "cover-10"), "formation-3": ("formation-3", "formation-5",
                                                                           "formation-10")}


def env_kwargs_for(spec: BenchmarkSpec, env_id: str) -> dict[str, Any]:
    """The env kwargs of ``env_id`` in this benchmark (``--env-kwargs``, plus FIXED_OBS with ``--transfer``)."""
    fixed = FIXED_OBS.get(env_id.split("-")[0], {}) if spec.transfer else {}
    return {**fixed, **spec.env_kwargs}


def transfer_spec(spec: BenchmarkSpec, envs: Sequence[str] | None = None) -> BenchmarkSpec:
    """The transfer grid: MAGAC on the sources and on every target N (or on ``envs`` of them), in
    ``<log_folder>/transfer``."""
    every = [e for targets in TRANSFER.values() for e in targets]
    unknown = sorted(set(envs or []) - set(every))
    if unknown:
        raise ValueError(f"--transfer runs on {', '.join(every)}; not on {', '.join(unknown)}")
    envs = list(envs) if envs else every
    return BenchmarkSpec(**{**vars(spec), "algos": ["magac"], "envs": envs, "transfer": True,
                            "log_folder": Path(spec.log_folder) / "transfer",
                            "study_name": f"{spec.study_name}-transfer"})


def run_key(algo: str, env_id: str, seed: int) -> str:
    """The queue's name for one grid point, ``algo|env_id|seed`` (``parse_key`` inverts it)."""
    return f"{algo}|{env_id}|{seed}"


def parse_key(key: str) -> tuple[str, str, int]:
    """``(algo, env_id, seed)`` from a ``run_key``."""
    algo, env_id, seed = key.split("|")
    return algo, env_id, int(seed)


def run_dir(spec: BenchmarkSpec, algo: str, env_id: str, seed: int) -> Path:
    """The run folder of one grid point: ``<log_folder>/<algo>/<env>_<seed + 1>`` (a fixed place to resume)."""
    return Path(spec.log_folder) / algo / f"{env_id}_{seed + 1}"


def learners(env_id: str, env_kwargs: dict[str, Any]) -> int:
    """How many learning agents ``env_id`` has with ``env_kwargs`` (episodes -> agent-steps)."""
    from .wrappers import make_vec_env

    env = make_vec_env(env_id, **env_kwargs)
    n = int(env.num_agents)
    env.close()
    return n


def finished(path: Path) -> dict[str, Any] | None:
    """The results of a finished run (``results.json`` with a score, not interrupted), else None."""
    res = path / "results.json"
    if not res.is_file():
        return None
    info = json.loads(res.read_text())
    return info if "score" in info and not info.get("interrupted") else None


def grid_budget(spec: BenchmarkSpec, env_id: str) -> int:
    """A run's budget on ``env_id`` in agent-steps: the grid's episodes x 25 env steps x learning agents."""
    return spec.episodes * EPISODE_STEPS * learners(env_id, env_kwargs_for(spec, env_id))


def run_params(spec: BenchmarkSpec, algo: str, env_id: str) -> tuple[dict[str, Any], int]:
    """The ``-params`` of a fresh run of (algo, env id) in this grid (its ``-params``, the budget, a replay
    buffer no larger than the budget) and the budget in agent-steps."""
    total = grid_budget(spec, env_id)
    params: dict[str, Any] = {**spec.params, "n_timesteps": total}
    entry, _ = for_budget(hyperparams_for(algo, env_id)[0], total)
    buffer = params.get("buffer_size", entry.get("buffer_size", 1_000_000))
    params["buffer_size"] = min(int(buffer), total)  # never fills past the budget
    return params, total


def expected_config(spec: BenchmarkSpec, algo: str, env_id: str) -> dict[str, Any]:
    """The ``config.yml`` that a run of (algo, env id) in this grid records with the zoo as it is now."""
    params, total = run_params(spec, algo, env_id)
    with warnings.catch_warnings():  # the run itself warned about its reward kwargs, if at all
        warnings.simplefilter("ignore", UserWarning)
        return resolve_config(algo, env_id, params, env_kwargs_for(spec, env_id), budget=total)


def train_one(spec: BenchmarkSpec, algo: str, env_id: str, seed: int) -> dict[str, Any]:
    """Train (or resume) one grid point; its results. ``work`` skips (and counts) the finished ones first."""
    path = run_dir(spec, algo, env_id, seed)
    env_kwargs = env_kwargs_for(spec, env_id)
    params, total = run_params(spec, algo, env_id)
    resume = checkpoints(path)
    if resume:
        steps, zip_path = resume[-1]
        params["n_timesteps"] = total - steps
    path.mkdir(parents=True, exist_ok=True)
    train = TrainSpec(algo=algo, env_id=env_id, log_folder=Path(spec.log_folder), seed=seed, params=params,
                      env_kwargs=env_kwargs, eval_freq=max(1, total // spec.curve_evals),
                      eval_episodes=spec.curve_episodes, final_episodes=spec.eval_episodes,
                      save_freq=max(1, total // spec.checkpoints), save_replay_buffer=True, keep_checkpoints=1,
                      tensorboard_log=None, device=spec.device, trained_agent=resume[-1][1] if resume else None,
                      total_timesteps=total,
                      argv=["sb3-magac", "benchmark", f"run {run_key(algo, env_id, seed)}"], verbose=1)
    if params["n_timesteps"] <= 0:  # the last checkpoint is the end: score it
        train.params["n_timesteps"] = 1
    return train_run(train, run_dir=path)


def grid_keys(spec: BenchmarkSpec) -> list[str]:
    """The grid's run keys in queue order: seed-major, so a partial benchmark has every cell of the first
    seeds."""
    return [run_key(algo, env_id, seed) for seed in spec.seeds for env_id in spec.envs for algo in spec.algos]


def enqueue(study: Any, spec: BenchmarkSpec) -> int:
    """Queue every grid point not queued, running or done yet (a failed run is queued again); how many
    were added."""
    states = _optuna().trial.TrialState
    queued = {t.user_attrs.get("run") for t in study.get_trials(
        deepcopy=False, states=(states.WAITING, states.RUNNING, states.COMPLETE))}
    added = 0
    for key in grid_keys(spec):
        if key not in queued:
            study.enqueue_trial({"run": key}, user_attrs={"run": key})
            added += 1
    return added


def pending_and_new(study: Any, spec: BenchmarkSpec) -> tuple[list[str], list[str]]:
    """The keys of the queue's waiting or running runs (of any grid), and those of ``spec``'s grid that the
    queue has never had (``enqueue`` would add them)."""
    states = _optuna().trial.TrialState
    trials = study.get_trials(deepcopy=False)
    pending = sorted({k for t in trials if t.state in (states.WAITING, states.RUNNING)
                      and (k := t.user_attrs.get("run")) is not None})
    known = {t.user_attrs.get("run") for t in trials}
    return pending, [k for k in grid_keys(spec) if k not in known]


def progress(spec: BenchmarkSpec, key: str) -> int:
    """The agent-steps of a run's last checkpoint (0: none, so it starts from scratch)."""
    found = checkpoints(run_dir(spec, *parse_key(key)))
    return found[-1][0] if found else 0


def resume_first(study: Any, spec: BenchmarkSpec) -> list[str]:
    """Queue the grid's runs that have a checkpoint ahead of those that have none, most advanced first; the
    keys put ahead ([] when the queue is in that order already, and left as it is).

    A stopped worker puts its run back at the end of the queue (optuna pops queued trials in the order they
    were queued), so without this a restart would train the grid's untouched seeds before it finishes the
    half-done ones. The waiting runs are withdrawn (``withdraw``, which any worker popping one meanwhile
    respects) and queued again in the new order; the grid's seed-major order holds among equals."""
    states = _optuna().trial.TrialState
    grid = grid_keys(spec)
    waiting = [k for t in study.get_trials(deepcopy=False, states=(states.WAITING,))
               if (k := t.user_attrs.get("run")) in grid]
    done = {k: progress(spec, k) for k in waiting}
    if waiting == sorted(waiting, key=lambda k: -done[k]):
        return []
    withdrawn, _ = withdraw(study, spec)
    done.update({k: progress(spec, k) for k in withdrawn if k not in done})  # a dead worker's, re-queued by it
    order = sorted(withdrawn, key=lambda k: (-done[k], grid.index(k)))
    for key in order:
        study.enqueue_trial({"run": key}, user_attrs={"run": key})
    return [k for k in order if done[k]]


def queue_url(spec: BenchmarkSpec) -> str:
    """The storage URL of this benchmark's queue (``--storage``, default: SQLite in the logs folder)."""
    return spec.storage or default_storage(spec.log_folder)


def open_queue(spec: BenchmarkSpec) -> tuple[str, Any]:
    """The storage URL and the study of this benchmark's queue (created when absent)."""
    storage = queue_url(spec)
    return storage, make_study(storage, spec.study_name, sampler="random", pruner="none", heartbeat=spec.heartbeat)


# what a queued run computes besides its key: stored with the queue, so no worker runs a key with others
RUN_SETTINGS = ("episodes", "eval_episodes", "curve_evals", "curve_episodes", "checkpoints", "env_kwargs", "transfer",
                "params")
# a setting added after queues were stored: a queue without it was queued with this value
SETTING_DEFAULTS: dict[str, Any] = {"params": {}}


def run_settings(spec: BenchmarkSpec) -> dict[str, Any]:
    """The settings of ``spec`` that change what a queued run computes, as JSON values."""
    return json.loads(json.dumps({k: getattr(spec, k) for k in RUN_SETTINGS}))


def settings_diff(stored: dict[str, Any], mine: dict[str, Any], where: str) -> list[str]:
    """``key: <where> <stored>, here <mine>`` for each run setting that differs (a setting added since the
    settings were stored counts as its ``SETTING_DEFAULTS`` value)."""
    stored = {**SETTING_DEFAULTS, **stored}
    return [f"{k}: {where} {stored.get(k)!r}, here {mine[k]!r}" for k in mine if stored.get(k) != mine[k]]


def check_run_settings(study: Any, spec: BenchmarkSpec) -> None:
    """Store ``spec``'s run settings with a queue that has none; refuse a ``spec`` whose settings differ.

    The queue holds run keys (algo, env id, seed) only, and each worker trains with its own command's
    budget, env kwargs, evaluation and checkpoint settings: a worker started with other flags than the
    grid's would run the grid's keys with them, into the same folders. This makes that an error."""
    mine, queued = run_settings(spec), study.user_attrs.get("run_settings")
    if queued is None:
        study.set_user_attr("run_settings", mine)
        return
    if diff := settings_diff(queued, mine, "queued"):
        raise ValueError(f"study {spec.study_name!r} at {queue_url(spec)} was queued with other run settings "
                         f"({'; '.join(diff)}): give this command the queue's flags (--budget, --env-kwargs, "
                         "--eval-episodes, --curve-evals, --curve-episodes, --checkpoints, --transfer, -params), or "
                         "put a new grid in another -f (run folders are <-f>/<algo>/<env>_<seed + 1>, whatever the "
                         "--study-name)")


FOLDER_SETTINGS = "benchmark_settings.json"


def check_folder_settings(spec: BenchmarkSpec) -> None:
    """The run folders under ``spec.log_folder`` belong to one set of run settings, whatever the queue: the
    first benchmark there records them in ``benchmark_settings.json``, a later one with others (a new
    ``--study-name`` or a fresh queue with another budget) is refused, so it never takes or resumes a run of
    another variant as its own."""
    path = Path(spec.log_folder) / FOLDER_SETTINGS
    mine = run_settings(spec)
    if not path.is_file():
        atomic_write(path, lambda p: p.write_text(json.dumps(mine, indent=1) + "\n"))
        return
    if diff := settings_diff(json.loads(path.read_text()), mine, "there"):
        raise ValueError(f"the runs under {spec.log_folder} were made with other run settings ({'; '.join(diff)}, "
                         f"{path}): give this command their flags, or put a variant in another -f (run folders do "
                         "not depend on --study-name)")


def requeue_dead(study: Any) -> None:
    """Fail the trials of workers whose heartbeat went stale; the retry callback queues their runs again."""
    with heartbeat_api():
        _optuna().storages.fail_stale_trials(study)


def withdraw(study: Any, spec: BenchmarkSpec) -> tuple[list[str], list[str]]:
    """Take the grid's queued (WAITING) runs off the queue; the withdrawn keys, and those of the grid that
    are running (left alone: stop their workers to stop them; they resume from their checkpoints later).
    The run of a worker that died (stale heartbeat) is re-queued first, and so withdrawn too.

    A withdrawn run becomes a FAIL trial with the ``withdrawn`` user attribute, so a later ``benchmark``
    whose grid holds it queues it again (as any failed run). The attribute is set first: a worker that
    pops the trial in the instant before its state changes sees it and skips the run (``work``).
    """
    states = _optuna().trial.TrialState
    requeue_dead(study)  # a dead worker's run is queued again: withdrawn below
    grid = set(grid_keys(spec))
    withdrawn, running = [], []
    # optuna has no public verb that changes a trial it did not hand out: use the study's storage directly
    for trial in study.get_trials(deepcopy=False, states=(states.WAITING, states.RUNNING)):
        key = trial.user_attrs.get("run")
        if key not in grid:
            continue
        if trial.state == states.RUNNING:
            running.append(key)
            continue
        study._storage.set_trial_user_attr(trial._trial_id, "withdrawn", True)
        if study._storage.get_trial(trial._trial_id).state == states.WAITING:
            study._storage.set_trial_state_values(trial._trial_id, states.FAIL)
            withdrawn.append(key)
        else:  # a worker popped it meanwhile: it skips the run (see ``work``)
            running.append(key)
    return sorted(withdrawn), sorted(running)


class Worked(NamedTuple):
    """What one worker did with the runs it popped: trained (to the end, or resumed and finished), found
    finished already (their results.json read, nothing trained: a log folder carried without its queue), and
    failed (among the trained)."""

    trained: int
    found: int
    failed: int


def work(spec: BenchmarkSpec, study: Any, poll: float = 5.0) -> Worked:
    """Pop and run queued grid points until none is waiting or running (or ``spec.max_runs`` are trained).

    The run is the trial's ``run`` user attribute, whatever grid queued it: a worker helps with every run
    of its study (one study = one budget; another budget needs another ``--study-name``). Adding algorithms,
    env ids or seeds to a study later queues just the new runs. A popped run that is finished already is
    scored from its results.json and counted as found, not trained (nor toward ``max_runs``).
    """
    optuna = _optuna()
    trained, found, failed = 0, 0, 0

    def objective(trial: Any) -> float:
        nonlocal trained, found, failed
        if "run" not in trial.user_attrs:  # not a queued run: another worker took the last one first
            trial.set_user_attr("empty", True)
            raise optuna.TrialPruned("no queued run left")
        key = trial.user_attrs["run"]
        if trial.user_attrs.get("withdrawn"):  # popped as ``withdraw`` took it off the queue
            raise optuna.TrialPruned(f"run {key} was withdrawn")
        trial.set_user_attr("worker", f"{os.uname().nodename}:{os.getpid()}")
        algo, env_id, seed = parse_key(key)
        if (done := finished(run_dir(spec, algo, env_id, seed))) is not None:
            found += 1
            return float(done["score"])
        trained += 1
        try:
            return float(train_one(spec, algo, env_id, seed)["score"])
        except KeyboardInterrupt:  # this worker was stopped (Ctrl-C, kill): its run goes back on the queue
            with held():  # for any worker, resumed from the checkpoint that train_run saved at the stop
                study.enqueue_trial({"run": key}, user_attrs={"run": key})
            raise
        except (ValueError, RuntimeError) as err:
            failed += 1
            print(f"sb3-magac benchmark: run {key} failed: {err}", file=sys.stderr, flush=True)
            raise

    states = optuna.trial.TrialState
    while spec.max_runs is None or trained < spec.max_runs:
        requeue_dead(study)
        waiting = study.get_trials(deepcopy=False, states=(states.WAITING,))
        if waiting:
            study.optimize(objective, n_trials=1, catch=(ValueError, RuntimeError))
            continue
        if not study.get_trials(deepcopy=False, states=(states.RUNNING,)):
            break
        time.sleep(poll)  # others are running: wait, in case one dies and its run comes back
    return Worked(trained, found, failed)  # the queue is done, or --max-runs reached (between runs, never inside one)


def check_params(spec: BenchmarkSpec) -> None:
    """Raise ``ZooError`` before anything is queued when ``-params`` does not fit every (algo, env id) of the
    grid (an unknown key or a mistyped value for one of them), or sets what the benchmark sets itself."""
    if "n_timesteps" in spec.params:
        raise ZooError("-params n_timesteps: the benchmark sets the budget itself; use --budget (episodes)")
    if not spec.params:
        return
    for env_id in spec.envs:
        total = grid_budget(spec, env_id)
        for algo in spec.algos:
            resolve_config(algo, env_id, spec.params, env_kwargs_for(spec, env_id), budget=total)


def benchmark(spec: BenchmarkSpec, workers: int = 1, worker_only: bool = False,
              worker_argv: list[str] | None = None, report_only: bool = False) -> dict[str, Any]:
    """Queue the grid (unless ``worker_only``), work on it with ``workers`` processes, write the tables
    (``report_only``: just the tables, from the runs finished so far). ``workers=0`` only queues the grid,
    for workers started elsewhere (``--worker``, on any machine that reaches the storage), and writes no
    table (a table of the new grid would replace the one of a wider grid in the same folder)."""
    from .report import results, write_report  # report imports this module

    for algo in spec.algos:
        algo_class(algo)
    for env_id in spec.envs:  # an unknown env id or env kwarg: one error before anything is queued
        learners(env_id, env_kwargs_for(spec, env_id))
    check_params(spec)
    if report_only:
        if not (found := results(spec)):  # a typo'd folder or grid would otherwise replace a table with an empty one
            raise ValueError(
                f"no finished runs of the grid ({' '.join(spec.algos)} x {' '.join(spec.envs)} x seeds "
                f"{' '.join(map(str, spec.seeds))}) under {spec.log_folder}; the tables there are left as they "
                "are: check -f/--log-folder, --algos, --envs and --seeds, or drop --report to queue and run them")
        return {"storage": queue_url(spec), "added": 0, "resumed_first": [], "worked": Worked(0, 0, 0),
                "failed_workers": 0, "queued_total": None, **write_report(spec, found)}
    storage, study = open_queue(spec)
    check_run_settings(study, spec)
    check_folder_settings(spec)
    added = 0 if worker_only else enqueue(study, spec)
    ahead = [] if worker_only else resume_first(study, spec)
    children = [subprocess.Popen(worker_argv) for _ in range(workers - 1)] if worker_argv else []
    try:
        worked = work(spec, study) if workers > 0 else Worked(0, 0, 0)
    except KeyboardInterrupt:  # stopped (kill reaches this process only): stop the local workers too
        for child in children:
            if child.poll() is None:
                child.send_signal(signal.SIGTERM)
        raise
    finally:
        for child in children:
            child.wait()
    out = {"storage": storage, "added": added, "resumed_first": ahead, "worked": worked,
           "failed_workers": sum(c.returncode != 0 for c in children),
           "queued_total": len(study.get_trials(deepcopy=False))}
    if not worker_only and workers > 0:  # queue-only leaves the tables of the runs so far as they are
        out.update(write_report(spec, results(spec)))
    return out
