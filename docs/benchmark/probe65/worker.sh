#!/usr/bin/env bash
# usage: worker.sh "<algo>:<arm>:<seed>" ...   runs each in order from /work/p65
cd /work/p65
for job in "$@"; do
  IFS=: read -r algo arm seed <<< "$job"
  echo "$(date -u +%T) start $arm-s$seed"
  start=$(date +%s)
  .venv/bin/sb3-magac train --algo "$algo" --env tag-3v1 -n 375000 --seed "$seed" --final-episodes 1000 \
    --eval-freq 37500 --eval-episodes 20 --threads 1 --no-progress -f "docs/benchmark/probe65/$arm-s$seed" \
    -params buffer_size:375000 --env-kwargs reward:individual planar_actions:true > "/tmp/p65/$arm-s$seed.log" 2>&1
  echo "$(date -u +%T) end $arm-s$seed rc=$? wall=$(( $(date +%s)-start ))"
done
