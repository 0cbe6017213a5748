#!/usr/bin/env bash
# usage: worker.sh <queue file>   pops "<algo>:<arm>:<seed>" lines (under flock) and runs each from /work/p66
cd /work/p66
queue="$1"
while true; do
  job=$(flock "$queue.lock" bash -c 'head -n1 "$0"; sed -i 1d "$0"' "$queue")
  [ -z "$job" ] && break
  IFS=: read -r algo arm seed <<< "$job"
  echo "$(date -u +%T) start $arm-s$seed" >> docs/benchmark/probe66/queue.log
  start=$(date +%s)
  .venv/bin/sb3-magac train --algo "$algo" --env tag-3v1 -n 375000 --seed "$seed" --final-episodes 1000 \
    --eval-freq 37500 --eval-episodes 20 --threads 1 --no-progress -f "docs/benchmark/probe66/$arm-s$seed" \
    -params buffer_size:375000 --env-kwargs reward:individual planar_actions:true > "/tmp/p66/$arm-s$seed.log" 2>&1
  rc=$?
  echo "$(date -u +%T) end $arm-s$seed rc=$rc wall=$(( $(date +%s)-start ))" >> docs/benchmark/probe66/queue.log
done
