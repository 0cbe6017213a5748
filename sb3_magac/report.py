"""The benchmark's report: the paper's Table 2 (markdown and CSV, mean and 95% CI over seeds), the
learning-curve figure per env id, the verdict of MAGAC's best row against the best baseline, and the
transfer table, all from the run folders' ``results.json`` (nothing here trains)."""

from __future__ import annotations

import csv
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .benchmark import TRANSFER, BenchmarkSpec, env_kwargs_for, expected_config, finished, run_dir
from .common.evaluation import confidence_interval
from .experiment import score
from .runs import load_model

# The grid's finished runs, per env id and algorithm: (run folder, its results.json), seeds in the grid's order.
Finished = dict[str, dict[str, list[tuple[Path, dict[str, Any]]]]]


def results(spec: BenchmarkSpec) -> Finished:
    """Finished runs of the grid, per env and algorithm, seeds in the grid's order: (run folder, results)."""
    out: Finished = {}
    for env_id in spec.envs:
        for algo in spec.algos:
            runs = [(path, info) for seed in spec.seeds
                    if (info := finished(path := run_dir(spec, algo, env_id, seed))) is not None]
            if runs:
                out.setdefault(env_id, {})[algo] = runs
    return out


def left_out(spec: BenchmarkSpec, found: Finished | None = None) -> dict[str, int]:
    """Finished runs of the grid's env ids in its log folder that the table leaves out (another
    algorithm's, or a seed outside the grid), counted per algorithm folder: a grid extended with a
    sub-list of algorithms or seeds writes the table of that sub-grid, and this says what else is there."""
    found = results(spec) if found is None else found
    tabled = {path for per_algo in found.values() for runs in per_algo.values() for path, _ in runs}
    counts: dict[str, int] = {}
    for env_id in spec.envs:
        pattern = re.compile(rf"{re.escape(env_id)}_\d+")
        for path in sorted(Path(spec.log_folder).glob(f"*/{env_id}_*")):
            if pattern.fullmatch(path.name) and path not in tabled and finished(path) is not None:
                counts[path.parent.name] = counts.get(path.parent.name, 0) + 1
    return counts


def other_settings(spec: BenchmarkSpec, found: Finished | None = None) -> dict[str, tuple[int, list[str]]]:
    """The table's runs whose ``config.yml`` is not what a run of their grid point records with the zoo as it
    is now (the zoo or the code changed since they ran): per ``"<algo> on <env id>"``, how many and the keys
    that differ. A finished run is never trained again, so its score stands for settings of its own; a run
    without a readable config.yml is not judged, nor are the runs of an (algo, env id) that the zoo no longer
    takes (the tables are written before this, and a check must not stop the report)."""
    found = results(spec) if found is None else found
    out: dict[str, tuple[int, list[str]]] = {}
    for env_id, per_algo in found.items():
        for algo, runs in per_algo.items():
            try:
                want = expected_config(spec, algo, env_id)
            except ValueError:  # ZooError included
                continue
            for path, _ in runs:
                try:
                    have = yaml.safe_load((path / "config.yml").read_text()) or {}
                except (OSError, yaml.YAMLError):
                    continue
                if not isinstance(have, dict):
                    continue
                if keys := {k for k in {*have, *want} if have.get(k) != want.get(k)}:
                    n, before = out.get(f"{algo} on {env_id}", (0, []))
                    out[f"{algo} on {env_id}"] = (n + 1, sorted({*before, *keys}))
    return out


def curves(spec: BenchmarkSpec, found: Finished | None = None) -> dict[str, dict[str, list[Any]]]:
    """The figures' runs, per env and algorithm: exactly the table's (``found``, default ``results(spec)``:
    finished, of the grid's seeds), so a run still training or a seed outside the grid changes neither."""
    from .plotting import load_run

    found = results(spec) if found is None else found
    return {env_id: {algo: [run for path, _ in runs if (run := load_run(path))] for algo, runs in per_algo.items()}
            for env_id, per_algo in found.items()}


def write_tables(spec: BenchmarkSpec, found: Finished | None = None) -> tuple[Path, Path, list[Path]]:
    """Table 2 (markdown and CSV) and one learning-curve figure per env id, of ``found`` (default
    ``results(spec)``). A row of one seed gives the CI over its episodes instead, marked "(episodes)" (CSV:
    ``ci_over``)."""
    from .plotting import plot_curves

    found = results(spec) if found is None else found
    rows = []
    for env_id, per_algo in found.items():
        for algo, runs in per_algo.items():
            infos = [info for _, info in runs]
            mean, ci = _over_seeds([(float(i["score"]), float(i.get("score_ci", float("nan")))) for i in infos])
            rows.append({"env_id": env_id, "algo": algo, "score": mean, "ci95": ci, "seeds": len(infos),
                         "episodes_per_seed": min(int(i["n_episodes"]) for i in infos),
                         "ci_over": "seeds" if len(infos) > 1 else "episodes",
                         "env_steps": int(infos[0]["env_steps"]),
                         "wall_time_s": round(float(np.mean([i["wall_time_s"] for i in infos])), 1)})
    folder = Path(spec.log_folder)
    folder.mkdir(parents=True, exist_ok=True)
    md, csv_path = folder / "benchmark.md", folder / "benchmark.csv"
    fields = ["env_id", "algo", "score", "ci95", "seeds", "episodes_per_seed", "env_steps", "wall_time_s",
              "ci_over"]
    with csv_path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)
    lines = ["| env | algo | score | 95% CI (seeds) | seeds | episodes/seed | env steps | s/run |",
             "|---|---|---:|---:|---:|---:|---:|---:|"]
    for env_id in spec.envs:
        for r in sorted((r for r in rows if r["env_id"] == env_id), key=lambda r: -r["score"]):
            over = "" if r["ci_over"] == "seeds" else " (episodes)"  # one seed: no CI over seeds to give
            lines.append(f"| {env_id} | {r['algo']} | {r['score']:.2f} | ± {r['ci95']:.2f}{over} | {r['seeds']} | "
                         f"{r['episodes_per_seed']} | {r['env_steps']} | {r['wall_time_s']:.0f} |")
    md.write_text("\n".join(lines + leads(rows, spec.envs)) + "\n")
    pngs = []
    for env_id, per_algo in curves(spec, found).items():
        pngs.append(plot_curves(per_algo, env_id, folder / f"{env_id}_curves.png"))
    return md, csv_path, pngs


def write_report(spec: BenchmarkSpec, found: Finished) -> dict[str, Any]:
    """Everything a benchmark writes from the finished runs ``found``: Table 2 and the figures, the
    folder's runs the table leaves out, and with ``spec.transfer`` the transfer table (when the grid has
    its source env); the paths and counts, keyed as ``benchmark`` returns them."""
    out: dict[str, Any] = {}
    out["table"], out["csv"], out["figures"] = write_tables(spec, found)
    out["left_out"] = left_out(spec, found)
    out["other_settings"] = other_settings(spec, found)
    if spec.transfer and (written := write_transfer(spec)) is not None:
        out["transfer"], out["transfer_csv"] = written
    return out


OURS = ("magac", "magac-dd")


def margin_verdict(margin: float, ci_a: float, ci_b: float, a: str = "a", b: str = "b") -> str:
    """Row a's lead ``margin`` over row b against both rows' 95% CIs, in words: the reading of "best with a
    margin larger than the CI" (Table 2) that the report and ``benchmarks/compare_runs.py`` give."""
    if np.isnan([ci_a, ci_b]).any():
        return "no CI to compare with"
    if margin <= 0:
        return "behind"
    over_a, over_b = margin > ci_a, margin > ci_b
    return ("larger than both CIs" if over_a and over_b else f"larger than {a}'s CI only" if over_a
            else f"larger than {b}'s CI only" if over_b else "inside both CIs")


def leads(rows: list[dict[str, Any]], envs: Sequence[str]) -> list[str]:
    """Per env id, the better MAGAC row (MAGAC or MAGAC-DD) against the best baseline, the margin against
    both rows' 95% CIs: the reading of "best with a margin larger than the CI" (Table 2), in words."""
    out = []
    for env_id in envs:
        ranked = sorted((r for r in rows if r["env_id"] == env_id), key=lambda r: -r["score"])
        ours, theirs = ([r for r in ranked if (r["algo"] in OURS) == mine] for mine in (True, False))
        if not ours or not theirs:
            continue
        a, b = ours[0], theirs[0]
        margin = a["score"] - b["score"]
        verdict = margin_verdict(margin, a["ci95"], b["ci95"], a["algo"], b["algo"])
        single = " (a one-seed CI is over episodes, not seeds)" if "episodes" in (a["ci_over"], b["ci_over"]) else ""
        out.append(f"- {env_id}: {a['algo']} {margin:+.2f} on {b['algo']} (CIs ± {a['ci95']:.2f}, "
                   f"± {b['ci95']:.2f}): {verdict}{single}")
    return ["", "MAGAC's best row against the best baseline, per env id:", ""] + out if out else []


def _over_seeds(runs: list[tuple[float, float]]) -> tuple[float, float]:
    """Mean and 95% CI over seeds of ``(score, ci over episodes)`` runs; one seed keeps its episodes' CI."""
    if not runs:
        return float("nan"), float("nan")
    means = np.asarray([m for m, _ in runs])
    ci = confidence_interval(means) if len(runs) > 1 else runs[0][1]
    return round(float(means.mean()), 2), round(float(ci), 2)


def write_transfer(spec: BenchmarkSpec) -> tuple[Path, Path] | None:
    """The transfer table: each source model (trained at N=3), untouched, on every target N, beside MAGAC
    trained at that N; mean over seeds, 95% CI over seeds (over episodes for one seed). None, and the files
    left as they are, when the grid has no source env (a narrower ``--envs``)."""
    rows = []
    for source, targets in TRANSFER.items():
        if source not in spec.envs:
            continue
        models = [Path(i["model"]) for s in spec.seeds if (i := finished(run_dir(spec, "magac", source, s)))]
        for target in (t for t in targets if t in spec.envs):
            kwargs = env_kwargs_for(spec, target)
            moved = []
            for m in models:
                episodes = score(load_model("magac", m), target, spec.eval_episodes, **kwargs)
                moved.append((float(episodes.mean()), confidence_interval(episodes)))
            trained = [(float(i["score"]), float(i.get("score_ci", float("nan"))))
                       for s in spec.seeds if (i := finished(run_dir(spec, "magac", target, s)))]
            (m_mean, m_ci), (t_mean, t_ci) = _over_seeds(moved), _over_seeds(trained)
            rows.append({"source": source, "target": target, "transferred": m_mean, "transferred_ci95": m_ci,
                         "trained_at_target": t_mean, "trained_ci95": t_ci, "seeds": len(models)})
    if not rows:
        return None
    folder = Path(spec.log_folder)
    md, csv_path = folder / "transfer.md", folder / "transfer.csv"
    with csv_path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    lines = ["| trained on | run on | transferred (no training at N) | MAGAC trained at N | seeds |",
             "|---|---|---:|---:|---:|"]
    def cell(mean: float, ci: float) -> str:
        return "not run" if np.isnan(mean) else f"{mean:.2f} ± {ci:.2f}"

    lines += [f"| {r['source']} | {r['target']} | {cell(r['transferred'], r['transferred_ci95'])} | "
              f"{cell(r['trained_at_target'], r['trained_ci95'])} | {r['seeds']} |" for r in rows]
    md.write_text("\n".join(lines) + "\n")
    return md, csv_path
