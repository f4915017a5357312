#!/usr/bin/env bash
# Two deflect binaries on one config, stepping time only, with the placement of each binary in
# memory averaged out.
#
# An identical binary copied to another file runs at another speed: four copies of one build took
# 8.85, 9.37, 9.19 and 9.17 s for impact3d on one core, each repeatably, and after the page cache
# was dropped they ranked differently (the physical pages the kernel gives the file's code). So a
# difference of a few per cent between two builds is only seen over several copies of each, each
# read afresh: this script makes COPIES copies of each binary, drops the page cache (as root) and
# runs every copy of both in turn, ROUNDS times, alternating which binary goes first.
#
# Usage: bench/compare_binaries.sh A B [config]    (default config bench/configs/impact3d.json;
#        verify:PROBLEM:CONFIG times `deflect verify PROBLEM --config CONFIG`, e.g.
#        verify:sedov:bench/configs/sedov_100k.json)
#   THREADS=1 COPIES=4 ROUNDS=2
# Prints each run's stepping time (result.json wall_time_s), then per binary the mean and
# standard deviation over copies x rounds, and the ratio A / B of the means with the load average.
set -euo pipefail
cd "$(dirname "$0")/.."
a=$1 b=$2 config=${3:-bench/configs/impact3d.json}
threads=${THREADS:-1} copies=${COPIES:-4} rounds=${ROUNDS:-2}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for k in $(seq "$copies"); do cp "$a" "$work/A$k"; cp "$b" "$work/B$k"; done
sync
if [ "$(id -u)" = 0 ] && [ -w /proc/sys/vm/drop_caches ]; then echo 3 > /proc/sys/vm/drop_caches; dropped=yes; else dropped=no; fi
echo "== $(date -u '+%Y-%m-%d %H:%M UTC'), $threads thread(s), $copies copies x $rounds rounds, page cache dropped: $dropped, load average: $(cut -d' ' -f1-3 /proc/loadavg)"
run() {  # binary -> stepping seconds
  rm -rf "$work/out"
  if [[ "$config" == verify:* ]]; then
    IFS=: read -r _ problem problem_config <<< "$config"
    "$1" verify "$problem" --config "$problem_config" --threads "$threads" --json > "$work/log" 2>&1 ||
      { cat "$work/log" >&2; exit 1; }
    tail -n 1 "$work/log" | /usr/bin/python3 -c 'import json, sys; print(json.loads(sys.stdin.read())["wall_seconds"])'
    return
  fi
  "$1" solve "$config" --out "$work/out" --threads "$threads" > "$work/log" 2>&1 || { cat "$work/log" >&2; exit 1; }
  /usr/bin/python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["wall_time_s"])' "$work/out/result.json"
}
: > "$work/times"
for r in $(seq "$rounds"); do
  for k in $(seq "$copies"); do
    order="A B"; [ $(((r + k) % 2)) = 1 ] && order="B A"
    for which in $order; do echo "$which $k $(run "$work/$which$k")" | tee -a "$work/times"; done
  done
done
/usr/bin/python3 - "$work/times" <<'PY'
import statistics as st, sys
t = {"A": [], "B": []}
for line in open(sys.argv[1]):
    which, _, s = line.split()
    t[which].append(float(s))
for which in "AB":
    print(f"{which}: mean {st.mean(t[which]):.3f} s, sd {st.stdev(t[which]):.3f} s over {len(t[which])} runs")
print(f"A / B = {st.mean(t['A']) / st.mean(t['B']):.4f}")
PY
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
