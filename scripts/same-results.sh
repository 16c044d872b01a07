#!/usr/bin/env bash
# Checks that two builds of mountsweep give the same numbers: runs the shipped sweeps with both
# binaries and merges each pair of tables. `merge` drops rows that agree in every column but
# `elapsed_s` (floats compared bit for bit; a column only the newer build writes is left out of
# the comparison) and refuses, exit 2, a job whose rows differ; so a clean merge with every row
# an exact duplicate means the tables are identical in every column both have.
#
#   scripts/same-results.sh [--sweeps DIR] OLD_BINARY NEW_BINARY [SWEEP ...]
#
# SWEEP names a file DIR/SWEEP.toml (DIR: this repository's sweeps/, or the old checkout's when
# the sweep files gained keys the old build does not know); default: grid psd paper file road.
set -euo pipefail
dir=sweeps
if [ "${1:-}" = "--sweeps" ]; then
  dir=$(cd "$2" && pwd)
  shift 2
fi
old=$1 new=$2
shift 2
sweeps=("$@")
[ ${#sweeps[@]} -gt 0 ] || sweeps=(grid psd paper file road)
cd "$(dirname "$0")/.."
[ "$dir" = sweeps ] && dir=$PWD/sweeps
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for s in "${sweeps[@]}"; do
  "$old" run "$dir/$s.toml" --out "$work/old-$s.parquet" --quiet >/dev/null 2>&1
  "$new" run "$dir/$s.toml" --out "$work/new-$s.parquet" --quiet >/dev/null 2>&1
  line=$("$new" merge --out "$work/merged-$s.parquet" "$work/old-$s.parquet" "$work/new-$s.parquet" 2>&1 | head -1)
  jobs=$(sed -E 's/.*: ([0-9]+) of [0-9]+ jobs.*/\1/' <<<"$line")
  dups=$(sed -E 's/.*; ([0-9]+) exact duplicates.*/\1/' <<<"$line")
  if [ "$jobs" != "$dups" ]; then
    echo "$s: not identical: $line" >&2
    exit 1
  fi
  echo "$s: $jobs rows identical"
done
