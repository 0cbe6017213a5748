#!/usr/bin/env bash
# usage: worker.sh <queue file>   pops "<arm>|<seed>" lines (under flock) and runs each from /work/p71:
# look 71 (docs/results.md): arms mc0 (MAGAC, collision_weight 0), sc0 (SAC, collision_weight 0), s (SAC's
# cover-10 entry as it stands), each at 1000 episodes on cover-10.
cd /work/p71
queue="$1"
out=docs/benchmark/probe71
c0='env_kwargs:{reward: score+individual, difference_reward: 3, collision_weight: 0, num_agent_neighbors: 2, num_landmark_neighbors: 3}'
while true; do
  job=$(flock "$queue.lock" bash -c 'head -n1 "$0"; sed -i 1d "$0"' "$queue")
  [ -z "$job" ] && break
  IFS="|" read -r arm seed <<< "$job"
  case "$arm" in
    mc0) algo=magac; params=(-params "$c0") ;;
    sc0) algo=sac; params=(-params "$c0") ;;
    s) algo=sac; params=() ;;
  esac
  echo "$(date -u +%T) start $arm-s$seed" >> $out/queue.log
  start=$(date +%s)
  .venv/bin/sb3-magac train --algo "$algo" --env cover-10 -n 250000 --seed "$seed" --final-episodes 1000 \
    --eval-freq 25000 --eval-episodes 20 --threads 1 --no-progress -f "$out/$arm-s$seed" "${params[@]}" \
    > "$out/$arm-s$seed.log" 2>&1
  rc=$?
  echo "$(date -u +%T) end $arm-s$seed rc=$rc wall=$(( $(date +%s)-start ))" >> $out/queue.log
done
