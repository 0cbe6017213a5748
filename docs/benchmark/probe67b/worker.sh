#!/usr/bin/env bash
# usage: worker.sh <queue file>   pops "<budget>:<arm>:<beta>:<seed>" lines (under flock) and runs each from /work/p67b
# budget 1000: -n 75000 (stage 1); 5000: -n 375000 (stage 2); beta "-" runs without the noise_beta override
cd /work/p67b
queue="$1"
while true; do
  job=$(flock "$queue.lock" bash -c 'head -n1 "$0"; sed -i 1d "$0"' "$queue")
  [ -z "$job" ] && break
  IFS=: read -r budget arm beta seed <<< "$job"
  extra=(); [ "$beta" != "-" ] && extra=(noise_beta:"$beta")
  echo "$(date -u +%T) start $arm-s$seed" >> docs/benchmark/probe67b/queue.log
  start=$(date +%s)
  if [ "$budget" = 1000 ]; then
    .venv/bin/sb3-magac train --algo magac-dd --env tag-3v1 -n 75000 --seed "$seed" --final-episodes 1000 \
      --eval-freq 7500 --eval-episodes 20 --threads 1 --no-progress -f "docs/benchmark/probe67b/$arm-s$seed" \
      -params "${extra[@]}" 'env_kwargs:{reward: individual, planar_actions: true}' > "/tmp/p67b/$arm-s$seed.log" 2>&1
  else
    .venv/bin/sb3-magac train --algo magac-dd --env tag-3v1 -n 375000 --seed "$seed" --final-episodes 1000 \
      --eval-freq 37500 --eval-episodes 20 --threads 1 --no-progress -f "docs/benchmark/probe67b/$arm-s$seed" \
      -params buffer_size:375000 "${extra[@]}" --env-kwargs reward:individual planar_actions:true \
      > "/tmp/p67b/$arm-s$seed.log" 2>&1
  fi
  rc=$?
  echo "$(date -u +%T) end $arm-s$seed rc=$rc wall=$(( $(date +%s)-start ))" >> docs/benchmark/probe67b/queue.log
done
