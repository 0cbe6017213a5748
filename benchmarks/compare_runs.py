"""Two groups of finished runs, side by side: mean and 95% CI over seeds, Welch's t-test, and the
benchmark's verdict on the margin (``sb3_magac.report.margin_verdict``: larger than both CIs, one, or none).

Each argument is a run's ``results.json`` (as ``train`` and ``benchmark`` write it) or a folder searched
for them; a group is the files after ``--a`` / ``--b``. A seed found twice in a group is an error (the same
run copied twice would count double)::

    python benchmarks/compare_runs.py --a docs/benchmark/six1000-s54/magac-dd docs/benchmark/six1000-s55/magac-dd \\
        --b 'docs/benchmark/probe54/SND-sac-tag-6v2_s*.json' docs/benchmark/six1000-s55/sac
"""

from __future__ import annotations

import argparse
import glob
import json
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from sb3_magac.common.evaluation import confidence_interval
from sb3_magac.report import margin_verdict


def load_group(patterns: list[str]) -> dict[int, float]:
    """Seed -> final score over the runs the patterns name (files, globs, or folders holding results.json)."""
    files: list[Path] = []
    for pattern in patterns:
        for hit in sorted(glob.glob(pattern)) or [pattern]:
            path = Path(hit)
            if path.is_dir():
                files += sorted(path.rglob("results.json"))
            elif path.is_file():
                files.append(path)
            else:
                raise SystemExit(f"{hit}: no such file or folder (give results.json files, globs or run folders)")
    scores: dict[int, float] = {}
    for path in files:
        data = json.loads(path.read_text())
        if data.get("interrupted"):
            raise SystemExit(f"{path}: an interrupted run has no final score; finish or drop it")
        if data["seed"] in scores:
            raise SystemExit(f"{path}: seed {data['seed']} is in the group twice; name each run once")
        scores[data["seed"]] = float(data["score"])
    if not scores:
        raise SystemExit(f"no results.json under {patterns}")
    return dict(sorted(scores.items()))


def compare(a: dict[int, float], b: dict[int, float]) -> dict[str, Any]:
    """Means, CIs (Student's t over seeds, as the benchmark's table) and Welch's test of a - b."""
    xa, xb = np.asarray(list(a.values())), np.asarray(list(b.values()))
    margin = float(xa.mean() - xb.mean())
    ci_a, ci_b = confidence_interval(xa), confidence_interval(xb)
    test = stats.ttest_ind(xa, xb, equal_var=False)
    return {"a": (float(xa.mean()), ci_a, len(xa)), "b": (float(xb.mean()), ci_b, len(xb)), "margin": margin,
            "t": float(test.statistic), "p": float(test.pvalue), "verdict": margin_verdict(margin, ci_a, ci_b)}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--a", nargs="+", required=True, help="the first group's runs")
    parser.add_argument("--b", nargs="+", required=True, help="the second group's runs")
    args = parser.parse_args(argv)
    groups = {"a": load_group(args.a), "b": load_group(args.b)}
    result = compare(groups["a"], groups["b"])
    for name, scores in groups.items():
        mean, ci, n = result[name]
        print(f"{name}: {mean:.2f} ± {ci:.2f} ({n} seeds: " + ", ".join(f"{s}: {v:.2f}" for s, v in scores.items())
              + ")")
    print(f"a - b: {result['margin']:+.2f}, Welch t = {result['t']:.2f}, p = {result['p']:.3f}: {result['verdict']}")


if __name__ == "__main__":
    main()
