#!/usr/bin/env bash
# The paper-budget runs of docs/results.md (5000 episodes = 125k env steps), two lanes in parallel.
# 2 copies and one gradient step per VecEnv step: one update per 2 env steps (62.5k updates a run).
# Usage: nohup bash benchmarks/paper_lanes.sh > runs/lanes.log 2>&1 &
cd "$(dirname "$0")/.."
PY=.venv/bin/python
COMMON=(--env-steps 125000 --n-envs 2 --eval-every 25000 --eval-episodes 200 --policy-kwargs '{"hidden_dim": 64, "net_arch": [64, 64]}')
run() { local name=$1; shift; $PY benchmarks/train_eval.py "${COMMON[@]}" "$@" --out "runs/$name.json" > "runs/$name.log" 2>&1; }
( run cover3_dd --env cover-3 --kwargs '{"dual_critic": true}'
  run formation3 --env formation-3 --kwargs '{}'
  run tag3_magac --env tag-3v1 --kwargs '{}' ) &
( run tag3_dd --env tag-3v1 --kwargs '{"dual_critic": true}'
  run cover3_magac --env cover-3 --kwargs '{}' ) &
wait
