"""The run manager behind the command line: train, save atomically, score, plot."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm

from .common.evaluation import ScoreLogCallback, confidence_interval, episode_scores
from .magac import MAGAC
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


def atomic_save(model: BaseAlgorithm, path: Path) -> Path:
    """Save to a temporary name, then rename: an interrupted save never truncates a good zip."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp.zip")
    model.save(tmp)
    os.replace(tmp, path)
    return path


def score(model: Any, env_id: str, n_episodes: int, deterministic: bool = True, **env_kwargs: Any) -> np.ndarray:
    """Episode scores of ``model`` on fixed evaluation seeds (10 copies at a time)."""
    env = make_vec_env(env_id, n_envs=min(10, n_episodes), seed=EVAL_SEED, **env_kwargs)
    try:
        return episode_scores(model, env, n_episodes, deterministic=deterministic)
    finally:
        env.close()


@dataclass
class RunConfig:
    """One training run: what to train, for how long, where to write."""

    env_id: str = "cover-3"
    env_steps: int = 20_000
    n_envs: int = 4
    seed: int = 0
    out_dir: Path = Path("demo-run")
    algo_kwargs: dict[str, Any] = field(default_factory=dict)
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    eval_episodes: int = 200
    progress_bar: bool = True


def train(config: RunConfig) -> dict[str, Any]:
    """Train MAGAC, save ``model.zip`` and ``monitor.csv`` in ``out_dir``, score it and the random floor."""
    out = Path(config.out_dir)
    env = make_vec_env(config.env_id, n_envs=config.n_envs, seed=config.seed, **config.env_kwargs)
    model = MAGAC("GraphPolicy", env, seed=config.seed, **config.algo_kwargs)
    log = ScoreLogCallback(out / "monitor.csv")
    try:
        model.learn(config.env_steps * env.num_agents, callback=log, progress_bar=config.progress_bar)
    finally:  # Ctrl-C still leaves the model trained so far
        path = atomic_save(model, out / "model.zip")
    scores = score(model, config.env_id, config.eval_episodes, **config.env_kwargs)
    rand = score(RandomAgent(env.action_space, config.seed), config.env_id, config.eval_episodes,
                 deterministic=False, **config.env_kwargs)
    env.close()
    return {"model": path, "monitor": out / "monitor.csv", "score": float(scores.mean()),
            "score_ci": confidence_interval(scores), "random": float(rand.mean()),
            "random_ci": confidence_interval(rand), "episodes": len(log.rows)}


def plot_monitor(monitor_csv: Path, png: Path, title: str, lines: dict[str, float] | None = None,
                 window: int = 40) -> Path:
    """A learning curve from ``monitor.csv``: episode scores, their rolling mean, and reference lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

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
