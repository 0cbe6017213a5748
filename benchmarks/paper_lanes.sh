#!/usr/bin/env bash
# The paper-budget runs of docs/results.md (5000 episodes = 125k env steps), two lanes in parallel.
# gamma 0.95, lr 1e-3, batch 128 joint, alpha 0.02, H=64; 2 copies and one gradient step per VecEnv step
# (one update per 2 env steps, 62.5k updates a run). K=0 (the fast setting) where the actor's own
# observation suffices (cover, tag); K=3 on formation, whose observations do not show the other agents.
# Usage: nohup bash benchmarks/paper_lanes.sh > runs/lanes.log 2>&1 &
cd "$(dirname "$0")/.."
PY=.venv/bin/python
K0='{"hidden_dim": 64, "net_arch": [64, 64], "n_graph_layers": 0}'
K3='{"hidden_dim": 64, "net_arch": [64, 64]}'
COMMON=(--env-steps 125000 --n-envs 2 --eval-every 12500 --eval-episodes 200)
run() { local name=$1; shift; $PY benchmarks/train_eval.py "${COMMON[@]}" "$@" --out "runs/$name.json" > "runs/$name.log" 2>&1; }
( run cover3_magac_k0 --env cover-3 --policy-kwargs "$K0" --kwargs '{"gamma": 0.95, "global_reward": "reward"}'
  run cover3_dd_k0 --env cover-3 --policy-kwargs "$K0" --kwargs '{"gamma": 0.95, "global_reward": "reward", "dual_critic": true}' ) &
( run tag3_magac_k0 --env tag-3v1 --policy-kwargs "$K0" --kwargs '{"gamma": 0.95}'
  run formation3_magac_k3 --env formation-3 --policy-kwargs "$K3" --kwargs '{"gamma": 0.95}' ) &
wait
