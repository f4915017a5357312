#!/usr/bin/env bash
# Impact set-up cost: builds the particles of each resolution rung of configs/ladder/ (deflect
# solve to t = 1e-9 s: shape read, lattice carved, graded shells, impactor placed) and prints the
# particle counts and result.json's setup.build_seconds, with the load average before and after.
# The set-up's speed is measured here, not asserted in a test.
#
# Usage: bench/setup_bench.sh [path/to/deflect]      RUNGS="1m 50cm 25cm 12.5cm" (default: 1m 50cm 25cm)
set -euo pipefail
cd "$(dirname "$0")/.."
deflect=$(realpath "${1:-build/deflect}")
rungs=${RUNGS:-1m 50cm 25cm}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "== impact set-up: $(date -u '+%Y-%m-%d %H:%M UTC'), load average $(cut -d' ' -f1-3 /proc/loadavg)"
printf '%-8s %10s %10s %12s %14s\n' rung target impactor "build [s]" "wall [s]"
for rung in $rungs; do
  config=configs/ladder/inverse_test_$rung.json
  /usr/bin/python3 - "$config" "$work/spec.json" <<'PY'
import json, sys
src, dst = sys.argv[1:]
spec = json.load(open(src))
spec.pop('campaign', None)
spec['controls'] = {'t_end_s': 1e-9, 'history_interval_s': 1e-9, 'checkpoint_interval_wall_s': 1e9, 'seed': 1}
json.dump(spec, open(dst, 'w'))
PY
  start=$(date +%s.%N)
  "$deflect" solve "$work/spec.json" --out "$work/$rung" --threads 1 > "$work/$rung.log" 2>&1
  wall=$(echo "$(date +%s.%N) - $start" | bc)
  /usr/bin/python3 - "$work/$rung/result.json" "$rung" "$wall" <<'PY'
import json, sys
path, rung, wall = sys.argv[1:]
built = json.load(open(path))['setup']['particles']
print(f"{rung:8} {built['target_particles']:10d} {built['impactor_particles']:10d} {built['build_seconds']:12.3f} {float(wall):14.2f}")
PY
done
echo "   load average after: $(cut -d' ' -f1-3 /proc/loadavg)"

# The shape query of the set-up and the ejecta rule on the 49k-facet Itokawa model: its test prints
# the build, inside-test and distance times (they were asserted < 1 s there; now measured here).
tests=$(dirname "$deflect")/tests/test_impact
if [ -x "$tests" ]; then
  "$tests" "Itokawa 49k facets: inside test agrees with the winding number and the volume" | grep "^Itokawa query"
fi
