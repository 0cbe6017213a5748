#!/usr/bin/env bash
# usage: worker.sh <queue file>   pops "<algo>|<arm>|<seed>" lines (under flock) and runs each from /work/p69:
# the algorithm's cover-10 entry at 1000 episodes with planar_actions. Logs beside the runs.
cd /work/p69
queue="$1"
out=docs/benchmark/probe69
while true; do
  job=$(flock "$queue.lock" bash -c 'head -n1 "$0"; sed -i 1d "$0"' "$queue")
  [ -z "$job" ] && break
  IFS="|" read -r algo arm seed <<< "$job"
  echo "$(date -u +%T) start $arm-s$seed" >> $out/queue.log
  start=$(date +%s)
  .venv/bin/sb3-magac train --algo "$algo" --env cover-10 -n 250000 --seed "$seed" --final-episodes 1000 \
    --eval-freq 25000 --eval-episodes 20 --threads 1 --no-progress -f "$out/$arm-s$seed" \
    -params 'env_kwargs:{planar_actions: true}' > "$out/$arm-s$seed.log" 2>&1
  rc=$?
  echo "$(date -u +%T) end $arm-s$seed rc=$rc wall=$(( $(date +%s)-start ))" >> $out/queue.log
done
