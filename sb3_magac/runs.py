"""rl-zoo's logs layout: where a run's files live, atomic saves, and finding and loading what a run wrote.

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
                            the commit of the code (:func:`sb3_magac.provenance.source_commit`)
    source.diff             with a ``+dirty`` commit: the uncommitted changes to the package's code
                            (``git apply`` it on that commit to rerun the run's code)
    tensorboard_1/          tensorboard events (when tensorboard is installed)

Every zip and pickle is written to a temporary name and renamed, so an interrupted run never leaves a
truncated file where a good one was. Frequencies and budgets are in agent-steps (SB3 timesteps) and
converted to env steps in one place, ``env_steps_of``.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm

from .common.off_policy import MultiAgentOffPolicyAlgorithm, atomic_write, load_checked
from .hyperparams import algo_class

EVAL_SEED = 10_000  # evaluation episodes use seeds EVAL_SEED + copy, apart from training seeds


def atomic_save(model: BaseAlgorithm, path: Path) -> Path:
    """Save a model zip atomically: an interrupted save never truncates a good zip."""
    return atomic_write(Path(path), model.save)


def atomic_save_replay_buffer(model: BaseAlgorithm, path: Path) -> Path:
    """Pickle the replay buffer atomically (``path`` ends in ``.pkl``)."""
    return atomic_write(Path(path), model.save_replay_buffer)


def env_steps_of(timesteps: int | np.ndarray, n_agents: int) -> int | np.ndarray:
    """Agent-steps (SB3 timesteps) -> env steps: the one conversion the zoo and the logs use."""
    return timesteps // n_agents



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


def saved_env_kwargs(model: Path) -> dict[str, Any]:
    """The env kwargs a model was trained with: ``env_kwargs`` of the ``config.yml`` beside its zip (as
    rl-zoo reads its saved config), or ``{}`` where there is none."""
    import yaml

    config = Path(model).parent / "config.yml"
    return (yaml.safe_load(config.read_text()) or {}).get("env_kwargs") or {} if config.is_file() else {}


def load_model(algo: str, path: Path, env: Any = None, device: str = "auto", **kwargs: Any) -> BaseAlgorithm:
    """``<Algo>.load`` with a one-line error for a file that is missing, not a zip, truncated, or saved by
    another algorithm: the algorithms here check in their own ``load``, SB3's ``SAC`` through ``load_checked``."""
    cls, _ = algo_class(algo)
    if issubclass(cls, MultiAgentOffPolicyAlgorithm):
        return cls.load(Path(path), env=env, device=device, **kwargs)
    return load_checked(cls.load, cls.__name__, Path(path), env=env, device=device, **kwargs)
