#!/usr/bin/env bash
# Early stop, judged exactly: runs the demo's hidden-truth campaign (and, with TRUTHS, truths of
# bench/recovery.sh) with early_stop.enabled false, so every run goes to t_end, then replays the
# early-stop rule on those databases (build/bench/bench_early_stop): simulated time it would have
# saved on missing runs, and the successful or undecided runs it would have stopped.
#
# Usage: bench/early_stop.sh [path/to/deflect]     TRUTHS="demo strong-porous ..." (default: demo)
#   T_END=0.02   runs (and the truth run) to another t_end [s] than the demo's 10 ms, in their own folder
set -euo pipefail
cd "$(dirname "$0")/.."
deflect=$(realpath "${1:-build/deflect}")
truths=${TRUTHS:-demo}
t_end=${T_END:-}
work=build/bench-early-stop${t_end:+-t$t_end}   # inside the tree: the config's shape path is found from its parents
mkdir -p "$work"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
echo "== early stop replay: $(date -u '+%Y-%m-%d %H:%M UTC'), load average $(cut -d' ' -f1-3 /proc/loadavg)"
dbs=()
for name in $truths; do
  line=$(grep -E "^  \"$name " bench/recovery.sh || true)
  /usr/bin/python3 - configs/demo.json "$work/$name.json" "$name" "$line" "$t_end" <<'PY'
import json, sys
src, dst, name, line, t_end = sys.argv[1:]
doc = json.load(open(src))
if line.strip():
    values = line.strip().strip('"').split()[1:]
    axes = ["Y_s0_Pa", "Y_d0_Pa", "G_s0_Pa", "G_d0_Pa", "neg_P_min_Pa", "neg_Pd_min_Pa", "porosity"]
    doc["truth"]["parameters"] = {a: float(v) for a, v in zip(axes, values)}
doc["campaign"]["name"] = "early-stop-" + name
doc["campaign"]["early_stop"]["enabled"] = False
if t_end:
    doc["controls"]["t_end_s"] = float(t_end)
json.dump(doc, open(dst, "w"), indent=1)
PY
  if [ ! -f "$work/$name/demo_summary.json" ]; then
    "$deflect" demo --config "$work/$name.json" --out "$work/$name" --fresh > "$work/$name.log" 2>&1
  fi
  dbs+=("$work/$name/demo.sqlite")
done
build/bench/bench_early_stop "${dbs[@]}"
echo "   load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
