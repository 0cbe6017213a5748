"""The run manager behind the command line: rl-zoo's logs layout, training with evaluation and checkpoints,
atomic saves, scoring.

A run lives in ``<log_folder>/<algo>/<env_id>_<exp_id>/``::

    <env_id>.zip            the final model (also written on Ctrl-C or kill)
    best_model.zip          the best periodic evaluation so far
    rl_model_<T>_steps.zip  checkpoints every ``save_freq`` agent-steps (``replay_buffer_<T>_steps.pkl``,
                            ``rl_model_<T>_steps.time.json``: the training seconds up to it)
    evaluations.npz         timesteps, env_steps, results (n_evals, n_episodes), ep_lengths (as SB3's)
    monitor.csv             every training episode: score r, length l, seconds t, env_steps
    config.yml              the zoo entry actually used (the YAML entry plus overrides; a resumed
                            benchmark run: its whole budget as n_timesteps)
    args.yml, command.txt   the parsed arguments and the command line
    results.json            the final score (whole episodes, 95% CI), budget, wall time (a resumed
                            run's counts its earlier segments, up to the checkpoint it resumed from) and
                            the commit of the code (:func:`source_commit`)
    source.diff             with a ``+dirty`` commit: the uncommitted changes to the package's code
                            (``git apply`` it on that commit to rerun the run's code)
    tensorboard_1/          tensorboard events (when tensorboard is installed)

Every zip and pickle is written to a temporary name and renamed, so an interrupted run never leaves a
truncated file where a good one was. Frequencies and budgets are in agent-steps (SB3 timesteps) and
converted to env steps in one place, ``env_steps_of``.
"""

from __future__ import annotations

import functools
import json
import os
import re
import shlex
import sys
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList

from .common.evaluation import ScoreLogCallback, confidence_interval, episode_scores
from .common.off_policy import AgentLayout, MultiAgentOffPolicyAlgorithm, load_checked
from .hyperparams import (
    ZooError,
    algo_class,
    check_entry,
    hyperparams_for,
    merge,
    schedules,
    split_entry,
    unread_reward_kwargs,
)
from .stopping import held
from .wrappers import make_vec_env

EVAL_SEED = 10_000  # evaluation episodes use seeds EVAL_SEED + copy, apart from training seeds


class RandomAgent:
    """Uniform random actions with ``predict``'s signature: the floor every score is compared with."""

    def __init__(self, action_space: Any, seed: int = 0) -> None:
        self.action_space = action_space
        self.action_space.seed(seed)

    def predict(self, obs: np.ndarray, state: Any = None, episode_start: Any = None,
                deterministic: bool = False) -> tuple[np.ndarray, None]:
        return np.stack([self.action_space.sample() for _ in range(len(obs))]), None


def atomic_write(path: Path, write: Callable[[Path], Any]) -> Path:
    """``write(tmp)`` to a temporary name beside ``path``, then rename it over ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}{path.suffix}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def atomic_save(model: BaseAlgorithm, path: Path) -> Path:
    """Save a model zip atomically: an interrupted save never truncates a good zip."""
    return atomic_write(Path(path), model.save)


def atomic_save_replay_buffer(model: BaseAlgorithm, path: Path) -> Path:
    """Pickle the replay buffer atomically (``path`` ends in ``.pkl``)."""
    return atomic_write(Path(path), model.save_replay_buffer)


def env_steps_of(timesteps: int | np.ndarray, n_agents: int) -> int | np.ndarray:
    """Agent-steps (SB3 timesteps) -> env steps: the one conversion the zoo and the logs use."""
    return timesteps // n_agents


def fit_to_env(model: Any, env: Any) -> None:
    """Let ``model`` act on ``env``: a multi-agent model takes the env's agent layout (another N works when
    the observation sizes match: transfer); any model gets a clear error for a size mismatch."""
    if isinstance(model, MultiAgentOffPolicyAlgorithm):
        layout = AgentLayout.of(env)
        model._check_layout(layout)
        model.policy.set_agent_layout(layout.agent_classes)
    elif isinstance(model, BaseAlgorithm) and model.observation_space.shape != env.observation_space.shape:
        raise ValueError(f"the model sees observations of shape {model.observation_space.shape}, "
                         f"{getattr(env, 'env_id', 'the env')} gives {env.observation_space.shape}; "
                         f"train and run with the same observation sizes (num_agent_neighbors, ...)")


def score(model: Any, env_id: str, n_episodes: int, deterministic: bool = True, **env_kwargs: Any) -> np.ndarray:
    """Episode scores of ``model`` on fixed evaluation seeds (10 copies at a time)."""
    env = make_vec_env(env_id, n_envs=min(10, n_episodes), seed=EVAL_SEED, **env_kwargs)
    try:
        fit_to_env(model, env)
        return episode_scores(model, env, n_episodes, deterministic=deterministic)
    finally:
        env.close()


# ----------------------------------------------------------------------------------------------------- runs


def run_dirs(log_folder: Path, algo: str, env_id: str) -> list[tuple[int, Path]]:
    """The runs of ``algo`` on ``env_id`` under ``log_folder``, as (exp_id, folder), oldest first."""
    base = Path(log_folder) / algo
    pattern = re.compile(rf"{re.escape(env_id)}_(\d+)")
    found = [(int(m[1]), p) for p in base.glob(f"{env_id}_*") if p.is_dir() and (m := pattern.fullmatch(p.name))]
    return sorted(found)


def new_run_dir(log_folder: Path, algo: str, env_id: str) -> Path:
    """``<log_folder>/<algo>/<env_id>_<last id + 1>``, created (ids start at 1, as rl-zoo's)."""
    runs = run_dirs(log_folder, algo, env_id)
    exp_id = runs[-1][0] + 1 if runs else 1
    while True:  # another process may take the same id between listing and creating
        path = Path(log_folder) / algo / f"{env_id}_{exp_id}"
        try:
            path.mkdir(parents=True)
            return path
        except FileExistsError:
            exp_id += 1


def find_run_dir(log_folder: Path, algo: str, env_id: str, exp_id: int = 0) -> Path:
    """The run folder for ``exp_id`` (0: the latest); a missing one says what exists."""
    runs = run_dirs(log_folder, algo, env_id)
    if not runs:
        raise FileNotFoundError(f"no runs of {algo} on {env_id} under {Path(log_folder) / algo} "
                                f"(train one: sb3-magac train --algo {algo} --env {env_id} -f {log_folder})")
    if exp_id == 0:
        return runs[-1][1]
    for i, path in runs:
        if i == exp_id:
            return path
    raise FileNotFoundError(f"no run {env_id}_{exp_id} of {algo} under {Path(log_folder) / algo}; "
                            f"exp ids there: {', '.join(str(i) for i, _ in runs)}")


def model_path(run_dir: Path, env_id: str, load_best: bool = False, load_checkpoint: int | None = None) -> Path:
    """Which zip of a run to load: the final one, ``best_model.zip`` or ``rl_model_<K>_steps.zip``."""
    if load_best:
        path = run_dir / "best_model.zip"
    elif load_checkpoint is not None:
        path = run_dir / f"rl_model_{load_checkpoint}_steps.zip"
    else:
        path = run_dir / f"{env_id}.zip"
    if not path.is_file():
        have = sorted(p.name for p in run_dir.glob("*.zip"))
        raise FileNotFoundError(f"model file {path} not found; zips in that run: {', '.join(have) or 'none'}")
    return path


def checkpoints(run_dir: Path) -> list[tuple[int, Path]]:
    """The checkpoints of a run, as (agent-steps, zip), oldest first."""
    found = []
    for p in Path(run_dir).glob("rl_model_*_steps.zip"):
        m = re.fullmatch(r"rl_model_(\d+)_steps\.zip", p.name)
        if m:
            found.append((int(m[1]), p))
    return sorted(found)


def replay_buffer_beside(zip_path: Path) -> Path:
    """The replay buffer saved with a zip: ``replay_buffer_<T>_steps.pkl`` for a checkpoint, else
    ``replay_buffer.pkl``."""
    m = re.fullmatch(r"rl_model_(\d+)_steps\.zip", Path(zip_path).name)
    name = f"replay_buffer_{m[1]}_steps.pkl" if m else "replay_buffer.pkl"
    return Path(zip_path).with_name(name)


def wall_time_beside(zip_path: Path) -> Path:
    """``<zip>.time.json``: the training seconds, over every resumed segment, that a checkpoint holds."""
    return Path(zip_path).with_suffix(".time.json")


def checkpoint_wall_time(zip_path: Path | None) -> float:
    """The training seconds behind a checkpoint (0 for none, or for a zip saved without a readable record:
    a timing record never stops a resume)."""
    if zip_path is None:
        return 0.0
    try:
        return float(json.loads(wall_time_beside(zip_path).read_text())["wall_time_s"])
    except (OSError, ValueError, KeyError, TypeError):
        return 0.0


def load_model(algo: str, path: Path, env: Any = None, device: str = "auto", **kwargs: Any) -> BaseAlgorithm:
    """``<Algo>.load`` with a one-line error for a file that is missing, not a zip, truncated, or saved by
    another algorithm: the algorithms here check in their own ``load``, SB3's ``SAC`` through ``load_checked``."""
    cls, _ = algo_class(algo)
    if issubclass(cls, MultiAgentOffPolicyAlgorithm):
        return cls.load(Path(path), env=env, device=device, **kwargs)
    return load_checked(cls.load, cls.__name__, Path(path), env=env, device=device, **kwargs)


# ------------------------------------------------------------------------------------------------ callbacks


class Every:
    """True once each time ``timesteps`` passes a multiple of ``freq`` (counted from the first call, so a
    continued run keeps its rhythm); never when ``freq <= 0``."""

    def __init__(self, freq: int) -> None:
        self.freq, self.next = int(freq), None

    def __call__(self, timesteps: int) -> bool:
        if self.freq <= 0:
            return False
        if self.next is None:
            self.next = (max(0, timesteps - 1) // self.freq + 1) * self.freq
        if timesteps < self.next:
            return False
        self.next = (timesteps // self.freq + 1) * self.freq
        return True


class EvalScoreCallback(BaseCallback):
    """Every ``eval_freq`` agent-steps: score the policy on whole episodes of a separate env (the same
    evaluation seeds each time), save ``best_model.zip`` atomically, append to ``evaluations.npz``, print
    one line, and call ``on_eval(timesteps, mean)``; a falsy answer stops training (tune's pruning)."""

    def __init__(self, eval_env: Any, eval_freq: int, n_episodes: int, run_dir: Path | None = None,
                 on_eval: Callable[[int, float], bool] | None = None, verbose: int = 1) -> None:
        super().__init__(verbose)
        self.eval_env, self.eval_freq, self.n_episodes = eval_env, int(eval_freq), int(n_episodes)
        self.run_dir, self.on_eval = run_dir, on_eval
        self.best = -np.inf
        self.timesteps: list[int] = []
        self.results: list[np.ndarray] = []
        self.every = Every(self.eval_freq)

    def _init_callback(self) -> None:
        """Continuing in the same run folder (a resumed benchmark run): keep the evaluations so far."""
        path = None if self.run_dir is None else self.run_dir / "evaluations.npz"
        if path is not None and path.is_file():
            with np.load(path) as old:
                keep = old["timesteps"] <= self.model.num_timesteps
                if keep.any() and old["results"].shape[1] == self.n_episodes:
                    self.timesteps = [int(t) for t in old["timesteps"][keep]]
                    self.results = list(old["results"][keep])
                    self.best = float(np.max(old["results"][keep].mean(axis=1)))

    def _on_step(self) -> bool:
        return self.evaluate() if self.every(self.num_timesteps) else True

    def evaluate(self) -> bool:
        """One evaluation now; returns whether training goes on."""
        self.eval_env.seed(EVAL_SEED)
        scores = episode_scores(self.model, self.eval_env, self.n_episodes, deterministic=True)
        mean, std = float(scores.mean()), float(scores.std())
        self.timesteps.append(self.num_timesteps)
        self.results.append(scores)
        improved = mean > self.best
        self.best = max(self.best, mean)
        n = int(self.eval_env.num_agents)
        if self.run_dir is not None:
            if improved:
                atomic_save(self.model, self.run_dir / "best_model.zip")
            ts = np.asarray(self.timesteps)
            atomic_write(self.run_dir / "evaluations.npz", lambda p: np.savez(
                p, timesteps=ts, env_steps=env_steps_of(ts, n), results=np.stack(self.results),
                ep_lengths=np.full((len(ts), self.n_episodes), 25)))
        self.logger.record("eval/score", mean)
        self.logger.record("eval/best_score", self.best)
        if self.verbose:
            print(f"eval  step {self.num_timesteps:>9} (env step {env_steps_of(self.num_timesteps, n):>7})  "
                  f"score {mean:9.2f} ± {std:6.2f}  best {self.best:9.2f}{'  (new best)' if improved else ''}",
                  flush=True)
        return True if self.on_eval is None else bool(self.on_eval(self.num_timesteps, mean))


class CheckpointCallback(BaseCallback):
    """``rl_model_<T>_steps.zip`` every ``save_freq`` agent-steps, written atomically (SB3's writes in place),
    with ``rl_model_<T>_steps.time.json``: the training seconds up to it, ``wall_offset`` (the seconds
    behind the checkpoint this run resumed from) included."""

    def __init__(self, save_freq: int, run_dir: Path, save_replay_buffer: bool = False,
                 keep: int | None = None, wall_offset: float = 0.0) -> None:
        super().__init__()
        self.run_dir, self.save_replay_buffer, self.keep = Path(run_dir), save_replay_buffer, keep
        self.every = Every(int(save_freq))
        self.wall_offset, self.t0 = wall_offset, time.time()

    def _on_training_start(self) -> None:
        self.t0 = time.time()

    def _on_step(self) -> bool:
        if self.every(self.num_timesteps):
            self.save()
        return True

    def save(self) -> Path:
        """Write the checkpoint of now (zip, replay buffer, time record; a stop signal waits until all
        three are complete), then drop the ones past ``keep``."""
        with held():
            path = atomic_save(self.model, self.run_dir / f"rl_model_{self.model.num_timesteps}_steps.zip")
            if self.save_replay_buffer:
                atomic_save_replay_buffer(self.model, replay_buffer_beside(path))
            elapsed = round(self.wall_offset + time.time() - self.t0, 1)
            record = json.dumps({"wall_time_s": elapsed}) + "\n"
            atomic_write(wall_time_beside(path), lambda p: p.write_text(record))
            if self.keep:  # drop older ones only after the new one is complete
                for _, old in checkpoints(self.run_dir)[:-self.keep]:
                    replay_buffer_beside(old).unlink(missing_ok=True)
                    wall_time_beside(old).unlink(missing_ok=True)
                    old.unlink(missing_ok=True)
        return path


# ------------------------------------------------------------------------------------------------- training


@dataclass
class TrainSpec:
    """Everything ``train_run`` needs; the CLI's ``train`` fills it from its flags."""

    algo: str = "magac"
    env_id: str = "cover-3"
    log_folder: Path = Path("logs")
    seed: int = 0
    params: dict[str, Any] = field(default_factory=dict)  # overrides of the zoo entry (-params, -n, --n-envs)
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    eval_freq: int = 10_000  # agent-steps; <= 0: no periodic evaluation
    eval_episodes: int = 20
    final_episodes: int = 200  # whole episodes scored at the end; 0: none
    save_freq: int = -1
    save_replay_buffer: bool = False
    keep_checkpoints: int | None = None  # keep only the last K checkpoints (None: all)
    tensorboard_log: str | None = ""  # "": the run folder when tensorboard is installed; None: off
    device: str = "auto"
    progress_bar: bool = False
    trained_agent: Path | None = None  # -i: continue this zip
    total_timesteps: int | None = None  # a resumed segment of a longer run: config.yml records this budget
    verbose: int = 1
    argv: list[str] | None = None
    args: dict[str, Any] | None = None


def resolve_config(algo: str, env_id: str, params: dict[str, Any], env_kwargs: dict[str, Any]) -> dict[str, Any]:
    """The zoo entry for (algo, env_id) plus overrides, checked: what ``config.yml`` records. Warns when an env
    kwarg that shapes the learning reward cannot reach the update (``hyperparams.unread_reward_kwargs``)."""
    entry, key = hyperparams_for(algo, env_id)
    config = merge(entry, params)
    if env_kwargs:
        config = merge(config, {"env_kwargs": env_kwargs})
    config = check_entry(algo, config, f"zoo/{algo}.yml[{key}] with overrides")
    if (why := unread_reward_kwargs(algo, config)) is not None:
        warnings.warn(f"{algo} on {env_id}: {why} (as it stands the run learns what it would learn without "
                      "these env_kwargs)", UserWarning, stacklevel=2)
    return config


def _check_policy_kwargs(model_cls: type[BaseAlgorithm], policy: str, policy_kwargs: dict[str, Any]) -> None:
    import inspect

    policy_cls = model_cls.policy_aliases.get(policy) if isinstance(policy, str) else policy
    if policy_cls is None:
        raise ZooError(f"unknown policy {policy!r} for {model_cls.__name__}; use one of "
                       f"{', '.join(model_cls.policy_aliases)}")
    params = inspect.signature(policy_cls.__init__).parameters
    if any(p.kind == p.VAR_KEYWORD for p in params.values()):
        return
    valid = sorted(k for k in params if k not in ("self", "observation_space", "action_space", "lr_schedule"))
    for key in policy_kwargs:
        if key not in params:
            raise ZooError(f"unknown policy_kwargs key {key!r} for {policy_cls.__name__}; valid: {', '.join(valid)}")


def _tensorboard(spec: TrainSpec, run_dir: Path) -> str | None:
    if spec.tensorboard_log is None:
        return None
    if spec.tensorboard_log:
        return str(Path(spec.tensorboard_log) / spec.env_id)
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        return None
    return str(run_dir)


ACTIVATIONS = {"relu": "ReLU", "tanh": "Tanh", "elu": "ELU", "leaky_relu": "LeakyReLU", "gelu": "GELU",
               "silu": "SiLU"}


def _policy_kwargs(kwargs: dict[str, Any]) -> dict[str, Any]:
    """YAML can only name an activation: ``activation_fn: tanh`` -> ``torch.nn.Tanh`` (no ``eval``)."""
    pk = dict(kwargs.get("policy_kwargs") or {})
    act = pk.get("activation_fn")
    if isinstance(act, str):
        import torch.nn as nn

        name = ACTIVATIONS.get(act.lower().removeprefix("nn."))
        if name is None:
            raise ZooError(f"unknown activation_fn {act!r}; use one of {', '.join(ACTIVATIONS)}")
        pk["activation_fn"] = getattr(nn, name)
    return {**kwargs, "policy_kwargs": pk} if pk else kwargs


def build(spec: TrainSpec, config: dict[str, Any]) -> tuple[BaseAlgorithm, Any]:
    """The env (``n_envs`` copies, seeded) and the model for a checked config; ``-i`` loads instead."""
    cls, _ = algo_class(spec.algo)
    zoo, kwargs = split_entry(spec.algo, config)
    kwargs = _policy_kwargs(kwargs)
    _check_policy_kwargs(cls, zoo["policy"], kwargs.get("policy_kwargs", {}))
    env = make_vec_env(spec.env_id, n_envs=zoo.get("n_envs", 1), seed=spec.seed, **zoo.get("env_kwargs", {}))
    try:
        if spec.trained_agent is not None:
            loaded = schedules(spec.algo, {k: v for k, v in spec.params.items() if k not in ("policy_kwargs", *zoo)})
            model = load_model(spec.algo, spec.trained_agent, env=env, device=spec.device, **loaded)
            replay = replay_buffer_beside(spec.trained_agent)
            if replay.is_file():
                model.load_replay_buffer(replay)
        else:
            model = cls(zoo["policy"], env, seed=spec.seed, device=spec.device, verbose=0, **kwargs)
    except BaseException:
        env.close()
        raise
    return model, env


_SOURCE_DIRS = ("sb3_magac", "wrappers", "zoo")  # the package's folders in a checkout (setup.cfg's package_dir)


class _PackageGit:
    """``git`` in the checkout under ``root`` that tracks the package's folders (``paths``), for
    :func:`checkout_commit` and :func:`checkout_diff`; :meth:`of` gives None when git does not track them."""

    def __init__(self, root: Path, paths: list[str]) -> None:
        self.root, self.paths = root, paths

    def __call__(self, *args: str) -> Any:
        import subprocess

        return subprocess.run(["git", *args], cwd=self.root, text=True, capture_output=True, timeout=10)

    @classmethod
    def of(cls, root: Path) -> _PackageGit | None:
        """Raises ``OSError`` / ``SubprocessError`` as git does (no git, a hung call)."""
        git = cls(root, [d for d in _SOURCE_DIRS if (root / d).is_dir()])
        if not git.paths or git("ls-files", "--error-unmatch", "--", f"{git.paths[0]}/__init__.py").returncode != 0:
            return None
        return git


def checkout_commit(root: Path) -> str | None:
    """``git rev-parse --short HEAD`` of the checkout that tracks the package's folders under ``root``, with
    ``+dirty`` when they have uncommitted changes; None when git does not track them there (a wheel unpacked
    into a venv that lies inside some other checkout is not that checkout's code)."""
    import subprocess

    try:
        if (git := _PackageGit.of(root)) is None:
            return None
        head = git("rev-parse", "--short", "HEAD")
        dirty = git("status", "--porcelain", "--", *git.paths).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    commit = head.stdout.strip() if head.returncode == 0 else ""
    return (commit + ("+dirty" if dirty else "")) or None


def checkout_diff(root: Path) -> str | None:
    """What ``+dirty`` stands for: the uncommitted changes to the package's folders under ``root`` as one patch
    (``git diff HEAD``, then each untracked file as a new file), so a run of uncommitted code can be replayed
    with ``git apply`` on its commit. None when there are none or git does not track the folders there."""
    import subprocess

    try:
        if (git := _PackageGit.of(root)) is None:
            return None
        parts = [git("diff", "HEAD", "--", *git.paths).stdout]
        untracked = git("ls-files", "--others", "--exclude-standard", "--", *git.paths).stdout.split("\n")
        parts += [git("diff", "--no-index", "--", "/dev/null", f).stdout for f in untracked if f]
    except (OSError, subprocess.SubprocessError):
        return None
    return "".join(parts) or None


def installed_commit(direct_url: dict[str, Any] | None) -> str | None:
    """The commit a non-editable install came from, from pip's PEP 610 record (``direct_url.json``): the
    ``vcs_info`` commit of a ``pip install git+...``, or the current HEAD of the local checkout it was built
    from (``pip install /path/to/sb3-magac``; that checkout may have moved on since, so a run's record names
    it as ``<commit> (from <path>)``). None for an install from an index or an archive, or no record."""
    if not isinstance(direct_url, dict):
        return None
    vcs = direct_url.get("vcs_info")
    if isinstance(vcs, dict) and vcs.get("commit_id"):
        return str(vcs["commit_id"])
    from urllib.parse import unquote, urlparse

    url = urlparse(str(direct_url.get("url", "")))
    if url.scheme != "file":
        return None
    src = Path(unquote(url.path))
    commit = checkout_commit(src) if src.is_dir() else None
    return f"{commit} (from {src})" if commit else None


@functools.lru_cache(maxsize=1)
def source_commit() -> str | None:
    """The commit of the code this process runs, recorded in results.json: the checkout's when the package is
    one (an editable install; ``+dirty`` with uncommitted changes), else the one pip recorded for the install
    (:func:`installed_commit`), else None. Read once per process, at the first run: the code a long worker
    runs is what it imported then, whatever is committed while it trains."""
    from importlib import metadata

    commit = checkout_commit(Path(__file__).resolve().parents[1])
    if commit is not None:
        return commit
    try:
        record = json.loads(metadata.distribution("sb3-magac").read_text("direct_url.json") or "null")
    except (metadata.PackageNotFoundError, ValueError):  # not installed, or a malformed record: no provenance
        return None
    return installed_commit(record)


@functools.lru_cache(maxsize=1)
def source_diff() -> str | None:
    """The uncommitted changes behind a ``+dirty`` :func:`source_commit` (:func:`checkout_diff` of the checkout
    this package runs from), read once per process with it; a run writes them to ``source.diff``."""
    return checkout_diff(Path(__file__).resolve().parents[1])


def _write_yaml(path: Path, data: Any) -> None:
    atomic_write(path, lambda p: p.write_text(yaml.safe_dump(data, sort_keys=False, default_flow_style=None)))


def train_run(spec: TrainSpec, on_eval: Callable[[int, float], bool] | None = None,
              run_dir: Path | None = None) -> dict[str, Any]:
    """Train one run into rl-zoo's layout (see the module docstring) and return its results.

    Ctrl-C (or, under the command line, ``kill``: :mod:`sb3_magac.stopping`) saves the model (atomically),
    with checkpoints on also a checkpoint of the stop (a resume goes on from there), and re-raises
    ``KeyboardInterrupt`` after writing ``results.json`` with ``"interrupted": true``.
    """
    commit, diff = source_commit(), source_diff()  # before training: the code this process runs
    config = resolve_config(spec.algo, spec.env_id, spec.params, spec.env_kwargs)
    if spec.trained_agent is not None:  # continue: the run's own config (when beside the zip) plus overrides
        previous = Path(spec.trained_agent).with_name("config.yml")
        if previous.is_file():
            config = check_entry(spec.algo, merge(yaml.safe_load(previous.read_text()), spec.params), str(previous))
    model, env = build(spec, config)  # bad input fails here, before a run folder exists
    run_dir = run_dir or new_run_dir(spec.log_folder, spec.algo, spec.env_id)
    model.tensorboard_log = _tensorboard(spec, run_dir)
    n_agents = int(env.num_agents)
    # a resumed benchmark run records its whole budget, not the rest it trains now (that is in params)
    _write_yaml(run_dir / "config.yml", config if spec.total_timesteps is None
                else {**config, "n_timesteps": spec.total_timesteps})
    if spec.args is not None:
        _write_yaml(run_dir / "args.yml", spec.args)
    (run_dir / "command.txt").write_text(shlex.join(spec.argv if spec.argv is not None else sys.argv) + "\n")
    if diff is not None and (commit or "").endswith("+dirty"):  # the uncommitted code this run trains with
        atomic_write(run_dir / "source.diff", lambda p: p.write_text(diff))
    callbacks: list[BaseCallback] = [ScoreLogCallback(run_dir / "monitor.csv")]
    eval_env = None
    if spec.eval_freq > 0 and spec.eval_episodes > 0:
        eval_env = make_vec_env(spec.env_id, n_envs=min(10, spec.eval_episodes), seed=EVAL_SEED,
                                **config.get("env_kwargs", {}))
        callbacks.append(EvalScoreCallback(eval_env, spec.eval_freq, spec.eval_episodes, run_dir, on_eval,
                                           verbose=spec.verbose))
    wall_before = checkpoint_wall_time(spec.trained_agent)  # resumed: the seconds its earlier segments took
    checkpoint = None
    if spec.save_freq > 0:
        checkpoint = CheckpointCallback(spec.save_freq, run_dir, spec.save_replay_buffer, spec.keep_checkpoints,
                                        wall_before)
        callbacks.append(checkpoint)
    final = run_dir / f"{spec.env_id}.zip"
    n_timesteps = int(config.get("n_timesteps", 100_000))
    copies = int(config.get("n_envs", 1))
    if spec.verbose:
        print(f"training {spec.algo} on {spec.env_id}: {n_timesteps} agent-steps = "
              f"{env_steps_of(n_timesteps, n_agents)} env steps ({n_agents} learning agents, "
              f"{copies} env cop{'y' if copies == 1 else 'ies'}), seed {spec.seed} -> {run_dir}", flush=True)
    t0, stop = time.time(), None
    try:
        model.learn(n_timesteps, callback=CallbackList(callbacks), progress_bar=spec.progress_bar,
                    reset_num_timesteps=spec.trained_agent is None, tb_log_name="tensorboard")
    except KeyboardInterrupt as err:  # Ctrl-C, or kill under the CLI (a ``Stopped``, which keeps its signal)
        stop = err
    finally:  # Ctrl-C, kill or an error: the model trained so far is saved, never a half-written zip
        with held():
            atomic_save(model, final)
            if spec.save_replay_buffer:
                atomic_save_replay_buffer(model, run_dir / "replay_buffer.pkl")
            if stop is not None and checkpoint is not None and getattr(checkpoint, "model", None) is not None:
                # a resume goes on from the stop, not from the checkpoint before it
                checkpoint.save()
        if eval_env is not None:
            eval_env.close()
    wall = wall_before + time.time() - t0
    result: dict[str, Any] = {"algo": spec.algo, "env_id": spec.env_id, "seed": spec.seed, "model": str(final),
                              "timesteps": int(model.num_timesteps),
                              "env_steps": int(env_steps_of(model.num_timesteps, n_agents)),
                              "n_agents": n_agents, "wall_time_s": round(wall, 1), "interrupted": stop is not None,
                              "commit": commit}
    if stop is None and spec.final_episodes > 0:
        scores = score(model, spec.env_id, spec.final_episodes, **config.get("env_kwargs", {}))
        result.update(score=float(scores.mean()), score_ci=confidence_interval(scores), score_std=float(scores.std()),
                      n_episodes=len(scores))
    env.close()
    atomic_write(run_dir / "results.json", lambda p: p.write_text(json.dumps(result, indent=1) + "\n"))
    result["run_dir"] = run_dir
    if stop is not None:
        print(f"interrupted: model saved to {final}", file=sys.stderr, flush=True)
        raise stop
    return result


def plot_monitor(monitor_csv: Path, png: Path, title: str, lines: dict[str, float] | None = None,
                 window: int = 40) -> Path:
    """A learning curve from ``monitor.csv``: episode scores, their rolling mean, and reference lines."""
    from .plotting import pyplot

    plt = pyplot()
    data = np.genfromtxt(monitor_csv, delimiter=",", names=True)
    x, r = np.atleast_1d(data["env_steps"]), np.atleast_1d(data["r"])
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(x, r, ".", alpha=0.15, color="tab:blue", label="episode score")
    if len(r) >= window:
        ax.plot(x[window - 1:], np.convolve(r, np.ones(window) / window, "valid"), color="tab:blue",
                label=f"rolling mean ({window} episodes)")
    for (name, value), color in zip((lines or {}).items(), ("tab:gray", "tab:green", "tab:red")):
        ax.axhline(value, ls="--", color=color, label=f"{name}: {value:.1f}")
    ax.set(xlabel="env steps", ylabel="episode score", title=title)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return png
