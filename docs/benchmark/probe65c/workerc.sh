#!/usr/bin/env bash
# usage: workerc.sh "<arm>:<seed>" ...   MAGAC on cover-3 at 1000 episodes from /work/p65c; arm mP adds planar_actions
cd /work/p65c
for job in "$@"; do
  IFS=: read -r arm seed <<< "$job"
  extra=(); [ "$arm" = mP ] && extra=(--env-kwargs planar_actions:true)
  echo "$(date -u +%T) start $arm-s$seed"
  start=$(date +%s)
  .venv/bin/sb3-magac train --algo magac --env cover-3 -n 75000 --seed "$seed" --final-episodes 1000 \
    --eval-freq 7500 --eval-episodes 20 --threads 1 --no-progress -f "docs/benchmark/probe65c/$arm-s$seed" \
    "${extra[@]}" > "/tmp/p65/c-$arm-s$seed.log" 2>&1
  echo "$(date -u +%T) end $arm-s$seed rc=$? wall=$(( $(date +%s)-start ))"
done
