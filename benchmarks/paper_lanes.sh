#!/usr/bin/env bash
# The paper-budget runs of docs/results.md (5000 episodes = 125k env steps), two lanes in parallel.
# Paper settings (gamma 0.99, lr 1e-3, batch 128, alpha 0.02, K=3, mean) with H=64 heads/encoder for speed,
# 2 copies and one gradient step per VecEnv step: one update per 2 env steps (62.5k updates a run).
# Usage: nohup bash benchmarks/paper_lanes.sh > runs/lanes.log 2>&1 &
cd "$(dirname "$0")/.."
PY=.venv/bin/python
H64='{"hidden_dim": 64, "net_arch": [64, 64]}'
COMMON=(--env-steps 125000 --n-envs 2 --eval-every 12500 --eval-episodes 200)
run() { local name=$1; shift; $PY benchmarks/train_eval.py "${COMMON[@]}" "$@" --out "runs/$name.json" > "runs/$name.log" 2>&1; }
( run cover3_magac --env cover-3 --policy-kwargs "$H64" --kwargs '{"global_reward": "reward"}'
  run cover3_dd --env cover-3 --policy-kwargs "$H64" --kwargs '{"dual_critic": true, "global_reward": "reward"}'
  run formation3_magac --env formation-3 --policy-kwargs "$H64" ) &
( run tag3_magac --env tag-3v1 --policy-kwargs "$H64"
  run tag3_dd --env tag-3v1 --policy-kwargs "$H64" --kwargs '{"dual_critic": true}'
  run cover3_nograph --env cover-3 --policy-kwargs '{"hidden_dim": 64, "net_arch": [64, 64], "n_graph_layers": 0}' \
      --kwargs '{"global_reward": "reward"}' ) &
wait
