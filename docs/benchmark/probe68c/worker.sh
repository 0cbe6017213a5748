#!/usr/bin/env bash
# usage: worker.sh <queue file>   pops "<budget>|<arm>|<settings, comma-separated>|<seed>" lines (under flock) and runs each
# from /work/p68c; budget 1000: -n 75000 (stage 1), 5000: -n 375000 (stage 2). Logs beside the runs.
cd /work/p68c
queue="$1"
out=docs/benchmark/probe68c
while true; do
  job=$(flock "$queue.lock" bash -c 'head -n1 "$0"; sed -i 1d "$0"' "$queue")
  [ -z "$job" ] && break
  IFS="|" read -r budget arm spec seed <<< "$job"; IFS=, read -r -a settings <<< "$spec"
  echo "$(date -u +%T) start $arm-s$seed" >> $out/queue.log
  start=$(date +%s)
  if [ "$budget" = 1000 ]; then
    .venv/bin/sb3-magac train --algo magac-dd --env tag-3v1 -n 75000 --seed "$seed" --final-episodes 1000 \
      --eval-freq 7500 --eval-episodes 20 --threads 1 --no-progress -f "$out/$arm-s$seed" \
      -params "${settings[@]}" 'env_kwargs:{reward: individual, planar_actions: true}' > "$out/$arm-s$seed.log" 2>&1
  else
    .venv/bin/sb3-magac train --algo magac-dd --env tag-3v1 -n 375000 --seed "$seed" --final-episodes 1000 \
      --eval-freq 37500 --eval-episodes 20 --threads 1 --no-progress -f "$out/$arm-s$seed" \
      -params buffer_size:375000 "${settings[@]}" --env-kwargs reward:individual planar_actions:true \
      > "$out/$arm-s$seed.log" 2>&1
  fi
  rc=$?
  echo "$(date -u +%T) end $arm-s$seed rc=$rc wall=$(( $(date +%s)-start ))" >> $out/queue.log
done
