#!/usr/bin/env bash
# Individual time steps on the graded impact target: the coarse inverse test (configs/
# inverse_test_coarse.json, full solid physics, 4,810 particles, one-particle impactor) to T_END
# with numerics.time_bins.max_bins = 0 (the global step), 4 and 6; 1 core; medians of REPEAT
# interleaved runs. Prints wall time, steps, sub-steps, particle updates, dV, and the total momentum
# and energy drift (max over the history rows, relative to the impactor's momentum / the energy).
#
# Usage: bench/time_bins.sh [path/to/deflect]      T_END=0.01 REPEAT=3 BINS="0 4 6"
set -euo pipefail
cd "$(dirname "$0")/.."
deflect=${1:-build/deflect}
t_end=${T_END:-0.01}
repeat=${REPEAT:-3}
bins=${BINS:-"0 4 6"}
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
echo "== time bins: coarse inverse test to $t_end s, 1 core, $(date -u '+%Y-%m-%d %H:%M UTC'), load average $(cut -d' ' -f1-3 /proc/loadavg)"
for b in $bins; do
  /usr/bin/python3 - configs/inverse_test_coarse.json "$work/bins_$b.json" "$b" "$t_end" <<'PY'
import json, os, sys
config = json.load(open(sys.argv[1]))
config.pop("campaign", None); config.pop("truth", None)
config["problem"]["shape"]["file"] = os.path.abspath(config["problem"]["shape"]["file"])
config["numerics"]["time_bins"] = {"max_bins": int(sys.argv[3])}
config["controls"] = {"t_end_s": float(sys.argv[4]), "history_interval_s": float(sys.argv[4]) / 20, "seed": 1}
json.dump(config, open(sys.argv[2], "w"))
PY
done
rows=()
for rep in $(seq "$repeat"); do
  for b in $bins; do
    "$deflect" solve "$work/bins_$b.json" --out "$work/run_${b}_$rep" > /dev/null
    rows+=("$b $work/run_${b}_$rep")
  done
done
echo "   load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
/usr/bin/python3 - "${rows[@]}" <<'PY'
import csv, json, math, sys
runs = {}
args = sys.argv[1:]
for text in args:
    bins, path = text.split(" ", 1)
    r = json.load(open(f"{path}/result.json"))
    table = list(csv.reader(open(f"{path}/history.h5.csv")))
    names = [h.split(" [")[0] for h in table[0]]
    data = [list(map(float, row)) for row in table[1:]]
    px, py, pz, energy = (names.index(n) for n in ("momentum_x", "momentum_y", "momentum_z", "total_energy"))
    first = data[0]
    p0 = math.sqrt(sum(first[k] ** 2 for k in (px, py, pz)))
    drift_p = max(math.sqrt(sum((row[k] - first[k]) ** 2 for k in (px, py, pz))) / p0 for row in data)
    drift_e = max(abs(row[energy] - first[energy]) / first[energy] for row in data)
    runs.setdefault(int(bins), []).append(dict(wall=r["wall_time_s"], steps=r["steps"], substeps=r["substeps"],
                                               updates=r["particle_updates"], dv=r["metrics"]["delta_v_m_s"],
                                               drift_p=drift_p, drift_e=drift_e))
print(f"{'max_bins':>8} {'wall [s]':>8} {'range':>11} {'steps':>6} {'sub-steps':>9} {'updates':>9} {'fewer':>6} "
      f"{'faster':>6} {'dV [m/s]':>14} {'dV vs global':>12} {'p drift':>8} {'E drift':>8}")
reference = None
for bins in sorted(runs):
    group = sorted(runs[bins], key=lambda r: r["wall"])
    m = group[len(group) // 2]
    if reference is None:
        reference = m
    print(f"{bins:>8} {m['wall']:>8.2f} {group[0]['wall']:>5.2f}-{group[-1]['wall']:<5.2f} {m['steps']:>6} {m['substeps']:>9} "
          f"{m['updates']:>9.3g} {reference['updates'] / m['updates']:>6.2f} {reference['wall'] / m['wall']:>6.2f} "
          f"{m['dv']:>14.8g} {abs(m['dv'] - reference['dv']) / abs(reference['dv']):>12.2e} {m['drift_p']:>8.1e} {m['drift_e']:>8.1e}")
PY
