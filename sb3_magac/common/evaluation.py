"""Scores of whole episodes, and a callback that logs them during training.

SB3's ``evaluate_policy`` counts per-slot episodes; a multi-agent VecEnv reports each env episode on
all N slots, so these helpers count every env episode once (slot ``e * N`` of copy ``e``).
"""

from __future__ import annotations

import csv
import time
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnv


def episode_scores(model: BaseAlgorithm | Any, env: VecEnv, n_episodes: int, deterministic: bool = True) -> np.ndarray:
    """Run ``model`` on ``env`` until ``n_episodes`` whole env episodes end; their scores (``episode.r``).

    Every copy runs the same number of episodes (the first ``n_episodes`` finished are kept), so short
    episodes do not bias the mean.
    """
    n = int(env.num_agents)
    # the policy groups the slots by its own N (fit_to_env and set_env give it the env's): another N would
    # read two copies of three agents where the env has one of six
    ours = getattr(getattr(model, "policy", None), "n_agents", n)
    if ours != n:
        raise ValueError(f"the model acts for {ours} agents and the env has {n}: model.set_env(env) first (or "
                         f"load(path, env=env)); it regroups the slots by {ours} otherwise")
    copies = env.num_envs // n
    per_copy = -(-n_episodes // copies)
    done_counts, scores = np.zeros(copies, dtype=int), []
    obs = env.reset()
    while (done_counts < per_copy).any():
        actions, _ = model.predict(obs, deterministic=deterministic)
        obs, _, dones, infos = env.step(actions)
        for e in range(copies):
            if dones[e * n] and "episode" in infos[e * n] and done_counts[e] < per_copy:
                scores.append(float(infos[e * n]["episode"]["r"]))
                done_counts[e] += 1
    return np.asarray(scores[:n_episodes])


# Student's t, 97.5% quantile, by degrees of freedom (beyond the last: the normal 1.96)
_T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262, 10: 2.228,
         12: 2.179, 15: 2.131, 20: 2.086, 30: 2.042, 60: 2.000, 120: 1.980}


def t_quantile(df: int) -> float:
    """The 97.5% quantile of Student's t with ``df`` degrees of freedom (the nearest tabled df at or below)."""
    return next((_T975[k] for k in sorted(_T975, reverse=True) if k <= df), _T975[1]) if df <= 120 else 1.96


def confidence_interval(x: np.ndarray) -> float:
    """Half-width of the 95% confidence interval of the mean (Student's t: 3 seeds are not 1000 episodes)."""
    x = np.asarray(x, dtype=float)
    return float(t_quantile(len(x) - 1) * x.std(ddof=1) / np.sqrt(len(x))) if len(x) > 1 else float("nan")


def score_text(mean: float, ci: float, n_episodes: int, extra: str = "") -> str:
    """``-95.51 ± 1.32 (95% CI, 200 episodes)``, the way every command prints a score; one episode has no CI."""
    extra = f", {extra}" if extra else ""
    if n_episodes < 2:
        return f"{mean:.2f} ({n_episodes} episode{extra}: no CI, score more with --n-episodes)"
    return f"{mean:.2f} ± {ci:.2f} (95% CI, {n_episodes} episodes{extra})"


class ScoreLogCallback(BaseCallback):
    """Writes a ``monitor.csv`` of training episodes (``r`` score, ``l`` length, ``t`` seconds, env steps)."""

    def __init__(self, path: str | Path) -> None:
        super().__init__()
        self.path = Path(path)
        self.rows: list[dict[str, float]] = []

    def _on_training_start(self) -> None:
        self.t0 = time.time()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.path.exists():  # resumed: drop the episodes past the checkpoint, which training now replays
            now = self.model.num_timesteps // int(self.training_env.num_agents)
            with self.path.open(newline="") as f:
                rows = list(csv.DictReader(f))
            if any(float(r["env_steps"]) > now for r in rows):
                with self.path.open("w", newline="") as f:
                    writer = csv.DictWriter(f, fieldnames=["r", "l", "t", "env_steps"])
                    writer.writeheader()
                    writer.writerows(r for r in rows if float(r["env_steps"]) <= now)
        self._file = self.path.open("a" if self.path.exists() else "w", newline="")
        self._writer = csv.DictWriter(self._file, fieldnames=["r", "l", "t", "env_steps"])
        if self._file.tell() == 0:
            self._writer.writeheader()

    def _on_step(self) -> bool:
        n = int(self.training_env.num_agents)
        infos, dones = self.locals["infos"], self.locals["dones"]
        for e in range(len(infos) // n):
            if dones[e * n] and "episode" in infos[e * n]:
                ep = infos[e * n]["episode"]
                row = {"r": round(float(ep["r"]), 4), "l": int(ep["l"]), "t": round(time.time() - self.t0, 2),
                       "env_steps": self.num_timesteps // n}
                self.rows.append(row)
                self._writer.writerow(row)
                self._file.flush()
        return True

    def _on_training_end(self) -> None:
        self._file.close()
