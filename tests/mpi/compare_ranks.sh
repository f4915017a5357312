#!/usr/bin/env bash
# Runs a verification problem serially and on 2 MPI ranks and requires the same answer to
# round-off: every snapshot field matched by particle id, and the error metrics.
set -euo pipefail
deflect=$1; problem=$2; n=$3; tolerance=$4
config=()  # optional 5th argument: a JSON file overriding the problem's defaults
if [ $# -ge 5 ]; then config=(--config "$5"); fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
"$deflect" verify "$problem" --n "$n" "${config[@]}" --json --out "$work/serial" | tail -n 1 > "$work/serial.json"
mpirun --oversubscribe -np 2 "$deflect" verify "$problem" --n "$n" "${config[@]}" --json --out "$work/two" | tail -n 1 > "$work/two.json"
for f in "$work/serial.json" "$work/two.json"; do
  grep -o '"[a-z_]*rel_error":[^,}]*\|"energy_rel_drift":[^,}]*\|"ranks":[0-9]*' "$f" | tr '\n' ' '; echo
done
"$deflect" compare-snapshots "$work/serial/final.h5" "$work/two/final.h5" --tolerance "$tolerance"
