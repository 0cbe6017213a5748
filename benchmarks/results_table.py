"""Markdown tables from the JSON files ``benchmarks/train_eval.py --out`` writes.

    python benchmarks/results_table.py runs/*.json
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def main(paths: list[str]) -> None:
    print("| run | env | algo kwargs | policy kwargs | env steps | updates | score (mean ± std, 200 eps) | wall s |")
    print("|---|---|---|---|---|---|---|---|")
    for p in sorted(paths):
        data = json.loads(Path(p).read_text())
        a, f = data["args"], data.get("final") or {}
        print(f"| {Path(p).stem} | {a['env']} | `{a['kwargs']}` | `{a['policy_kwargs']}` | {f.get('env_steps')} | "
              f"{f.get('updates')} | {f.get('score')} ± {f.get('std')} | {data['wall_s']} |")
    print("\nCurves (score at each evaluation):\n")
    for p in sorted(paths):
        data = json.loads(Path(p).read_text())
        print(f"- {Path(p).stem}: " + ", ".join(f"{r['env_steps'] // 1000}k: {r['score']}" for r in data["curve"]))


if __name__ == "__main__":
    main(sys.argv[1:])
