#!/usr/bin/env bash
# Throughput of scripts/ray_sweep.py with 2 Ray workers against two `lagoon` processes run
# by hand, on one machine: the same dataset (FRAMES frames, seed 21, one renderer a shard)
# in 2 shards, RUNS times, alternating. Prints each run's walls and the ratio of the
# shards' throughput (Ray's from submission to the last shard done; the Ray start-up and
# the merge reported apart), and checks both merged datasets are the same.
#   bash scripts/bench_scaleout.sh [FRAMES] [RUNS]     (after scripts/setup.sh and a release build)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
frames=${1:-240}
runs=${2:-2}
lagoon=target/release/lagoon
args=(--frames "$frames" --seed 21 --renderers 1)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
now() { date +%s.%N; }
for run in $(seq 1 "$runs"); do
  rm -rf "${work:?}"/*
  load=$(cut -d' ' -f1 /proc/loadavg)
  t0=$(now)
  "$lagoon" dataset "${args[@]}" --shard 0/2 --out "$work/hand-0" >/dev/null 2>&1 &
  a=$!
  "$lagoon" dataset "${args[@]}" --shard 1/2 --out "$work/hand-1" >/dev/null 2>&1 &
  b=$!
  wait "$a" "$b"
  hand=$(echo "$(now) - $t0" | bc)
  "$lagoon" merge dataset "$work/hand-0" "$work/hand-1" --out "$work/hand" >/dev/null
  t0=$(now)
  .venv/bin/python scripts/ray_sweep.py dataset --shards 2 --num-cpus 2 --out "$work/ray" \
    -- "${args[@]}" >"$work/ray.log" 2>&1
  total=$(echo "$(now) - $t0" | bc)
  shards=$(sed -n 's/^ray_sweep: shards finished \([0-9.]*\) s after submission$/\1/p' "$work/ray.log")
  cmp -s "$work/hand/manifest.json" "$work/ray/manifest.json" && diff -rq "$work/hand/images" "$work/ray/images" >/dev/null \
    && same=identical || same=DIFFERENT
  awk -v r="$run" -v l="$load" -v f="$frames" -v h="$hand" -v s="$shards" -v t="$total" -v same="$same" 'BEGIN {
    printf "run %d (load %s): by hand %.1f s (%.1f frames/s); Ray shards %.1f s (%.1f frames/s), whole driver %.1f s; Ray/hand throughput %.2f; %s\n",
      r, l, h, f / h, s, f / s, t, h / s, same }'
done
