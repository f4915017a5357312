#!/usr/bin/env bash
# Two deflect builds on 1 and 2 MPI ranks, interleaved: Sedov 10^5 (bench/configs/sedov_100k.json,
# 40 steps) and the coarse inverse test to t = 1.5 ms; the newer build also with
# numerics.newton_across_ranks false on Sedov (every cross-rank pair on both ranks). Prints each
# run's stepping time (Sedov: verify's wall_seconds; coarse: the history's wall time from the first
# row to the last), then per case the mean over ROUNDS and the 2-rank efficiencies.
#
# Usage: bench/ranks_ab.sh BEFORE AFTER        ROUNDS=4    (about 2.5 minutes on 2 cores)
set -euo pipefail
before=$1; after=$2; rounds=${ROUNDS:-4}
cd "$(dirname "$0")/.."
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
/usr/bin/python3 - configs/inverse_test_coarse.json bench/configs/sedov_100k.json "$work" <<'PY'
import json, sys
coarse = json.load(open(sys.argv[1]))
coarse.pop("campaign", None)
coarse["controls"]["t_end_s"] = 0.0015
json.dump(coarse, open(f"{sys.argv[3]}/coarse.json", "w"))
sedov = json.load(open(sys.argv[2]))
sedov.setdefault("numerics", {})["newton_across_ranks"] = False
json.dump(sedov, open(f"{sys.argv[3]}/sedov_both_ranks.json", "w"))
PY
echo "== $(date -u '+%Y-%m-%d %H:%M') UTC, load average $(cut -d' ' -f1-3 /proc/loadavg)"
launch() { local ranks=$1; shift; if [ "$ranks" = 1 ]; then "$@"; else mpirun --oversubscribe -np "$ranks" "$@"; fi; }
sedov() {  # ranks binary config tag
  launch "$1" "$2" verify sedov --config "$3" --json --threads 1 2>/dev/null | tail -n 1 |
    /usr/bin/python3 -c "import json, sys; print('sedov $4', json.load(sys.stdin)['wall_seconds'])"
}
coarse() {  # ranks binary tag
  launch "$1" "$2" solve "$work/coarse.json" --out "$work/run" --threads 1 > /dev/null 2>&1
  /usr/bin/python3 - "$work/run" "$3" <<'PY'
import csv, sys
table = list(csv.reader(open(f"{sys.argv[1]}/history.h5.csv")))
wall = [h.split(" [")[0] for h in table[0]].index("wall_time")
print("coarse", sys.argv[2], float(table[-1][wall]) - float(table[1][wall]))
PY
}
{
  for r in $(seq "$rounds"); do
    sedov 1 "$before" bench/configs/sedov_100k.json before-1; sedov 1 "$after" bench/configs/sedov_100k.json after-1
    sedov 2 "$before" bench/configs/sedov_100k.json before-2; sedov 2 "$after" bench/configs/sedov_100k.json after-2
    sedov 2 "$after" "$work/sedov_both_ranks.json" after-2-both-ranks
  done
  for r in $(seq "$rounds"); do
    coarse 1 "$before" before-1; coarse 1 "$after" after-1; coarse 2 "$before" before-2; coarse 2 "$after" after-2
  done
} | tee "$work/times.txt"
echo "== $(date -u '+%H:%M') UTC, load average $(cut -d' ' -f1-3 /proc/loadavg)"
/usr/bin/python3 - "$work/times.txt" <<'PY'
import collections, statistics, sys
runs = collections.defaultdict(list)
for line in open(sys.argv[1]):
    case, tag, seconds = line.split()
    runs[(case, tag)].append(float(seconds))
for (case, tag), t in sorted(runs.items()):
    print(f"{case:7} {tag:20} mean {statistics.mean(t):.3f} s over {len(t)} ({min(t):.3f}-{max(t):.3f})")
for case in ("sedov", "coarse"):
    mean = {tag: statistics.mean(t) for (c, tag), t in runs.items() if c == case}
    line = [f"2-rank efficiency before {mean['before-1'] / 2 / mean['before-2']:.3f}",
            f"after {mean['after-1'] / 2 / mean['after-2']:.3f}"]
    if "after-2-both-ranks" in mean:
        line.append(f"after with every cross pair on both ranks {mean['after-1'] / 2 / mean['after-2-both-ranks']:.3f}")
    print(f"{case}: " + ", ".join(line))
PY
