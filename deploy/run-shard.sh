#!/usr/bin/env bash
# One shard of a long Lagoon job, for array schedulers (the Slurm array script and the
# Kubernetes Indexed Job call it with their task index):
#
#   deploy/run-shard.sh [--dry-run] KIND INDEX COUNT SHARD_ROOT -- <the lagoon command's arguments>
#
# KIND is dataset, campaign or benchmark; it runs
#   lagoon dataset|dock-campaign|benchmark-planners ARGS --shard INDEX/COUNT --out SHARD_ROOT/shard-INDEX
# (`lagoon` from LAGOON, else PATH). A rerun of a dataset or campaign shard resumes. Join
# the shards afterwards with `lagoon merge KIND SHARD_ROOT/shard-* --out DIR`.
# --dry-run prints the command instead of running it.
set -euo pipefail

dry_run=0
if [ "${1:-}" = "--dry-run" ]; then dry_run=1; shift; fi
if [ $# -lt 5 ] || [ "$5" != "--" ]; then
  echo "usage: $0 [--dry-run] KIND INDEX COUNT SHARD_ROOT -- <lagoon arguments>" >&2
  exit 2
fi
kind=$1 index=$2 count=$3 root=$4
shift 5
case "$kind" in
  dataset) command=dataset ;;
  campaign) command=dock-campaign ;;
  benchmark) command=benchmark-planners ;;
  *) echo "$0: KIND must be dataset, campaign or benchmark, got '$kind'" >&2; exit 2 ;;
esac
if ! [[ "$index" =~ ^[0-9]+$ && "$count" =~ ^[0-9]+$ ]] || [ "$index" -ge "$count" ]; then
  echo "$0: expected 0 <= INDEX < COUNT, got INDEX '$index' COUNT '$count'" >&2
  exit 2
fi
for arg in "$@"; do
  case "$arg" in
    --shard|--shard=*|--out|--out=*) echo "$0: $arg is set by this script" >&2; exit 2 ;;
  esac
done
cmd=("${LAGOON:-lagoon}" "$command" "$@" --shard "$index/$count" --out "$root/shard-$index")
if [ "$dry_run" -eq 1 ]; then
  printf '%q ' "${cmd[@]}"
  echo
else
  exec "${cmd[@]}"
fi
