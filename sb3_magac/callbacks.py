"""The training callbacks behind ``train``: periodic whole-episode evaluation (``best_model.zip``,
``evaluations.npz``) and checkpoints with their replay buffer, every file written atomically
(:mod:`sb3_magac.runs`)."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from .common.evaluation import episode_scores
from .runs import (
    EVAL_SEED,
    atomic_save,
    atomic_save_replay_buffer,
    atomic_write,
    checkpoints,
    env_steps_of,
    replay_buffer_beside,
    wall_time_beside,
)
from .stopping import held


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
    behind the checkpoint this run resumed from) included.

    A checkpoint falls due in ``on_step`` but is written at the start of the next rollout (or at the end of
    training): SB3 calls ``on_step`` before it stores the step's transition and before the gradient steps
    of the rollout, so a checkpoint written there would resume with one vector step fewer in its buffer
    and one round of updates fewer than the run it came from had at ``T``."""

    def __init__(self, save_freq: int, run_dir: Path, save_replay_buffer: bool = False,
                 keep: int | None = None, wall_offset: float = 0.0) -> None:
        super().__init__()
        self.run_dir, self.save_replay_buffer, self.keep = Path(run_dir), save_replay_buffer, keep
        self.every = Every(int(save_freq))
        self.wall_offset, self.t0 = wall_offset, time.time()
        self.due = False

    def _on_training_start(self) -> None:
        self.t0 = time.time()

    def _on_step(self) -> bool:
        self.due = self.due or self.every(self.num_timesteps)
        return True

    def _on_rollout_start(self) -> None:
        if self.due:  # the previous rollout is stored and trained on
            self.save()

    def _on_training_end(self) -> None:
        if self.due:
            self.save()

    def save(self) -> Path:
        """Write the checkpoint of now (zip, replay buffer, time record; a stop signal waits until all
        three are complete), then drop the ones past ``keep``."""
        self.due = False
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
