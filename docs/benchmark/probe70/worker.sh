#!/usr/bin/env bash
# usage: worker.sh <queue file>   pops "<arm>|<seed>" lines (under flock) and runs each from /work/p70:
# MAGAC's cover-10 entry at 1000 episodes with one edge graph layer over the 2 nearest agents in the actor
# (probe 70, arm knn; as first run) or, since look 70b, in the global critic (arm knnc), and since look 70c with detach_others (arm knncd: this file).
cd /work/p70
queue="$1"
out=docs/benchmark/probe70
while true; do
  job=$(flock "$queue.lock" bash -c 'head -n1 "$0"; sed -i 1d "$0"' "$queue")
  [ -z "$job" ] && break
  IFS="|" read -r arm seed <<< "$job"
  echo "$(date -u +%T) start $arm-s$seed" >> $out/queue.log
  start=$(date +%s)
  .venv/bin/sb3-magac train --algo magac --env cover-10 -n 250000 --seed "$seed" --final-episodes 1000 \
    --eval-freq 25000 --eval-episodes 20 --threads 1 --no-progress -f "$out/$arm-s$seed" -params detach_others:true \
    'policy_kwargs:{hidden_dim: 128, net_arch: [128, 128], n_graph_layers: 0, encoder_mode: separate,
             critic_graph_layers: 1, critic_aggregation: edge, critic_graph_neighbors: 2, encoder_init: default,
             critic_encoder: false}' > "$out/$arm-s$seed.log" 2>&1
  rc=$?
  echo "$(date -u +%T) end $arm-s$seed rc=$rc wall=$(( $(date +%s)-start ))" >> $out/queue.log
done
