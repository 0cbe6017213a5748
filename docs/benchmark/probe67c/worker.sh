#!/usr/bin/env bash
# usage: worker.sh <queue file>   pops "<budget>:<arm>:<seed>" lines (under flock) and runs each from /work/p67c
# arms: sacSI (SAC), ddSI (MAGAC-DD, decay 0.999, detach_others); budget 1000: -n 75000, 5000: -n 375000
cd /work/p67c
queue="$1"
while true; do
  job=$(flock "$queue.lock" bash -c 'head -n1 "$0"; sed -i 1d "$0"' "$queue")
  [ -z "$job" ] && break
  IFS=: read -r budget arm seed <<< "$job"
  if [ "$arm" = sacSI ]; then algo=sac; extra=(); else algo=magac-dd; extra=(decay:0.999 detach_others:true); fi
  if [ "$budget" = 1000 ]; then n=75000; freq=7500; buf=(); else n=375000; freq=37500; buf=(buffer_size:375000); fi
  folder="docs/benchmark/probe67c/$arm$([ "$budget" = 5000 ] && echo 5)-s$seed"
  echo "$(date -u +%T) start $folder" >> docs/benchmark/probe67c/queue.log
  start=$(date +%s)
  .venv/bin/sb3-magac train --algo "$algo" --env tag-3v1 -n "$n" --seed "$seed" --final-episodes 1000 \
    --eval-freq "$freq" --eval-episodes 20 --threads 1 --no-progress -f "$folder" \
    -params "${buf[@]}" "${extra[@]}" 'env_kwargs:{reward: score+individual, planar_actions: true}' \
    > "/tmp/p67c/$(basename "$folder").log" 2>&1
  rc=$?
  echo "$(date -u +%T) end $folder rc=$rc wall=$(( $(date +%s)-start ))" >> docs/benchmark/probe67c/queue.log
done
