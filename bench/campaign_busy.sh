#!/usr/bin/env bash
# How busy the cores are over `deflect demo` (80 SPH runs in 8 scans, local launcher, 2 cores):
#   A  today's defaults: overlapped scans, wake-up on job exit, isolated MPI singletons;
#   B  as before them:   "overlap_scans": false and "launcher": {"isolated_singletons": false}
#      (Open MPI's default singleton start; the wake-up on job exit stays).
# Busy fraction = CPU time of the whole process tree (user + sys, /usr/bin/time) / (cores × wall);
# occupancy = Σ over runs (ended − submitted) / (cores × span of the campaign), from the database.
# Also prints runs, successes (the one success rule) and the truth check of each.
#
# Usage: bench/campaign_busy.sh [path/to/deflect]      CORES=2 VARIANTS="A B"
set -euo pipefail
cd "$(dirname "$0")/.."
deflect=$(realpath "${1:-build/deflect}")
cores=${CORES:-2}
variants=${VARIANTS:-"A B"}
work=build/bench-busy   # inside the tree: the demo config's shape path is found from its parents
rm -rf "$work"; mkdir -p "$work"
/usr/bin/python3 - configs/demo.json "$work/demo_before.json" <<'PY'
import json, sys
config = json.load(open(sys.argv[1]))
config["campaign"]["overlap_scans"] = False
config["campaign"]["launcher"]["isolated_singletons"] = False
json.dump(config, open(sys.argv[2], "w"), indent=1)
PY
echo "== campaign busy cores: deflect demo, $cores cores, $(date -u '+%Y-%m-%d %H:%M UTC'), load average $(cut -d' ' -f1-3 /proc/loadavg)"
for v in $variants; do
  if [ "$v" = A ]; then
    /usr/bin/time -f "%e %U %S" -o "$work/time_$v" "$deflect" demo --out "$work/$v" --cores "$cores" > "$work/log_$v" 2>&1
  else
    /usr/bin/time -f "%e %U %S" -o "$work/time_$v" "$deflect" demo --config "$work/demo_before.json" \
      --out "$work/$v" --cores "$cores" > "$work/log_$v" 2>&1
  fi
  /usr/bin/python3 - "$v" "$work/time_$v" "$work/$v/demo.sqlite" "$work/log_$v" "$cores" <<'PY'
import re, sqlite3, sys
variant, time_file, db, log, cores = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4], int(sys.argv[5])
wall, user, system = map(float, open(time_file).read().split()[-3:])
con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
first, last, held = con.execute(
    "select min(submitted_at_unix_s), max(ended_at_unix_s), sum(ended_at_unix_s - submitted_at_unix_s) from runs").fetchone()
runs = con.execute("select count(*) from runs").fetchone()[0]
text = open(log).read()
successes = re.search(r"\[demo\] (\d+) successful of (\d+) runs", text)
truth = re.search(r"truth inside every range: (\w+)", text)
print(f"{variant}: wall {wall:7.1f} s  cpu {user + system:7.1f} s  busy {(user + system) / (cores * wall):5.1%}"
      f"  occupancy {held / (cores * (last - first)):5.1%}  runs {runs}"
      f"  successes {successes.group(1) if successes else '?'}  truth inside every range: {truth.group(1) if truth else '?'}")
PY
done
echo "   load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
