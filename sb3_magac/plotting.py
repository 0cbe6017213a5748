"""``sb3-magac plot``: learning curves over seeds (the paper's Figures 5-7) and a final-score table (Table 2).

Each run folder's ``evaluations.npz`` gives a curve (mean score of the periodic evaluations against env
steps); a run's final score is its ``results.json`` (whole episodes after training), else its last
evaluation. Curves of one algorithm are put on a shared grid of env steps and shown as the mean over
seeds with a 95% confidence band; the table has the mean and 95% CI of the final scores over seeds.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .common.evaluation import confidence_interval


def pyplot() -> Any:
    """matplotlib's pyplot on the headless Agg backend (install the ``plot`` extra for matplotlib)."""
    try:
        import matplotlib
    except ImportError:
        raise ImportError("plotting needs matplotlib: pip install 'sb3-magac[plot]'") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


@dataclass
class Run:
    """One run folder's curve and final score."""

    path: Path
    env_steps: np.ndarray  # (n_evals,)
    curve: np.ndarray  # (n_evals,) mean score of each evaluation
    final: float
    final_ci: float
    n_episodes: int
    continued_from: Path | None = None  # train -i: the zip this run went on from


def load_run(path: Path) -> Run | None:
    """A run's curve and final score, or None when it has neither evaluations nor results yet."""
    evals, res = path / "evaluations.npz", path / "results.json"
    steps, curve = np.zeros(0), np.zeros(0)
    if evals.is_file():
        with np.load(evals) as data:
            steps, curve = data["env_steps"].astype(float), data["results"].mean(axis=1)
    final, ci, n, source = (float(curve[-1]) if len(curve) else float("nan")), float("nan"), 0, None
    if res.is_file():
        info = json.loads(res.read_text())
        if "score" in info:
            final, ci, n = float(info["score"]), float(info.get("score_ci", float("nan"))), int(info["n_episodes"])
        source = Path(info["continued_from"]) if info.get("continued_from") else None
    if not len(curve) and np.isnan(final):
        return None
    return Run(path, steps, curve, final, ci, n, source)


def join_continued(runs: list[Run]) -> list[Run]:
    """One run per seed: a run that a later one went on from (``train -i <run>/<zip>``, oldest first) is
    dropped, its curve put in front of the later run's (up to where that one starts). The source is found by
    its folder name beside the later run, so a moved logs folder keeps its chains."""
    by_name = {r.path.name: r for r in runs}
    joined: set[str] = set()
    for run in runs:
        src = run.continued_from
        if src is None or src.parent.name == run.path.name or src.parent.parent.name != run.path.parent.name:
            continue  # not continued, continued in its own folder (a benchmark resume), or from elsewhere
        if (prev := by_name.get(src.parent.name)) is None:
            continue
        before = prev.env_steps < run.env_steps[0] if len(run.env_steps) else np.ones(len(prev.env_steps), bool)
        run.env_steps = np.concatenate([prev.env_steps[before], run.env_steps])
        run.curve = np.concatenate([prev.curve[before], run.curve])
        joined.add(prev.path.name)
    return [r for r in runs if r.path.name not in joined]


def collect(log_folders: Path | list[Path], env_id: str, algos: list[str] | None = None) -> dict[str, list[Run]]:
    """Runs per algorithm under the logs folder(s) for ``env_id`` (all algorithms found when ``algos`` is
    None), a continued run and its source as one (:func:`join_continued`). With several folders the curves
    are labelled ``<folder name>/<algo>``."""
    from .runs import run_dirs

    folders = [Path(f) for f in (log_folders if isinstance(log_folders, list) else [log_folders])]
    names = [f.name for f in folders]
    labels = {f: f.name if names.count(f.name) == 1 else str(f) for f in folders}  # a shared name: the path
    out: dict[str, list[Run]] = {}
    for folder in folders:
        found = algos or (sorted(p.name for p in folder.iterdir() if p.is_dir()) if folder.is_dir() else [])
        for algo in found:
            runs = join_continued([r for _, p in run_dirs(folder, algo, env_id) if (r := load_run(p)) is not None])
            if runs:
                out[f"{labels[folder]}/{algo}" if len(folders) > 1 else algo] = runs
    log_folder = ", ".join(str(f) for f in folders)
    if not out:
        raise FileNotFoundError(f"no finished runs for {env_id} under {log_folder}"
                                f"{' for ' + ', '.join(algos) if algos else ''}; train some first "
                                f"(sb3-magac train --env {env_id} -f {log_folder})")
    return out


def mean_curve(runs: list[Run], points: int = 50) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(env steps, mean over seeds, 95% CI half-width) on the grid the runs share (up to the shortest)."""
    runs = [r for r in runs if len(r.curve)]
    if not runs:
        return np.zeros(0), np.zeros(0), np.zeros(0)
    end = min(r.env_steps[-1] for r in runs)
    start = max(r.env_steps[0] for r in runs)
    grid = np.linspace(start, end, points) if end > start else np.asarray([end])
    ys = np.stack([np.interp(grid, r.env_steps, r.curve) for r in runs])
    ci = np.asarray([confidence_interval(ys[:, j]) for j in range(len(grid))]) if len(runs) > 1 \
        else np.zeros(len(grid))
    return grid, ys.mean(axis=0), ci


def final_table(per_algo: dict[str, list[Run]]) -> list[dict[str, Any]]:
    """Rows of Table 2: per algorithm, the mean final score over seeds and its 95% CI (over episodes
    when there is one seed)."""
    rows = []
    for algo, runs in per_algo.items():
        finals = np.asarray([r.final for r in runs if not np.isnan(r.final)])
        if not len(finals):
            continue
        ci = confidence_interval(finals) if len(finals) > 1 else runs[0].final_ci
        rows.append({"algo": algo, "seeds": len(finals), "score": round(float(finals.mean()), 2),
                     "ci95": round(float(ci), 2), "episodes_per_seed": min(r.n_episodes for r in runs),
                     "runs": " ".join(r.path.name for r in runs)})
    return sorted(rows, key=lambda r: -r["score"])


def write_table(rows: list[dict[str, Any]], stem: Path, env_id: str) -> tuple[Path, Path]:
    """``<stem>.md`` (markdown) and ``<stem>.csv`` of the final-score rows."""
    md, csv_path = stem.with_suffix(".md"), stem.with_suffix(".csv")
    lines = [f"| {env_id} | score | 95% CI | seeds | episodes/seed |", "|---|---:|---:|---:|---:|"]
    lines += [f"| {r['algo']} | {r['score']:.2f} | ± {r['ci95']:.2f} | {r['seeds']} | {r['episodes_per_seed']} |"
              for r in rows]
    md.write_text("\n".join(lines) + "\n")
    with csv_path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=["env_id", *rows[0]] if rows else ["env_id"])
        writer.writeheader()
        for r in rows:
            writer.writerow({"env_id": env_id, **r})
    return md, csv_path


def plot_curves(per_algo: dict[str, list[Run]], env_id: str, png: Path,
                lines: dict[str, float] | None = None) -> Path:
    """The learning-curve figure: per algorithm the mean over seeds and a 95% band."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for algo, runs in per_algo.items():
        x, y, ci = mean_curve(runs)
        if not len(x):
            continue
        (line,) = ax.plot(x / 25, y, label=f"{algo} ({len(runs)} seed{'s' if len(runs) > 1 else ''})")
        ax.fill_between(x / 25, y - ci, y + ci, color=line.get_color(), alpha=0.2)
    for name, value in (lines or {}).items():
        ax.axhline(value, ls="--", lw=1, color="gray", label=f"{name}: {value:.1f}")
    ax.set(xlabel="training episodes (25 env steps each)", ylabel="evaluation score", title=env_id)
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return png


def plot_monitor(monitor_csv: Path, png: Path, title: str, lines: dict[str, float] | None = None,
                 window: int = 40) -> Path:
    """A learning curve from ``monitor.csv``: episode scores, their rolling mean, and reference lines."""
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
