#!/usr/bin/env bash
# Solver speed in one script run, side by side (issue "solver speed"): LAMMPS MACHDYN's impact3d at
# 1 and 2 cores (deflect as 1x1, 2x1 and 1x2 ranks x threads), the shock3d geometry at 1 core
# beside LAMMPS SPH, the coarse inverse test (full solid physics, to t = 1.5 ms) at 1 and 2 cores,
# and the 10^5-particle Sedov blast at 1 and 2 cores. Prints the load average before each part.
#
# Usage: bench/solver_speed.sh [path/to/deflect]
#   BASE=path/to/older/deflect   also times an older binary on the coarse inverse test (before/after
#                                in the same run; an older binary without --threads runs 1x1 and 2x1 only)
#   LMP=...                      LAMMPS with MACHDYN and SPH (default: bench/peers/build-lammps-machdyn.sh's)
#   PARTS="impact3d shock3d coarse sedov bins"   which parts to run (bins: bench/time_bins.sh)
#   REPEAT=3                     runs of each timing, interleaved; medians are shown (the machine is shared)
set -euo pipefail
cd "$(dirname "$0")/.."
deflect=${1:-build/deflect}
base=${BASE:-}
parts=${PARTS:-"impact3d shock3d coarse sedov bins"}
repeat=${REPEAT:-3}
PEERS_BUILD=${PEERS_BUILD:-/var/tmp/peers-build}
LMP=${LMP:-$PEERS_BUILD/lammps-build/lmp_smd}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
load() { echo "   load average: $(cut -d' ' -f1-3 /proc/loadavg)"; }
# run LAYOUT BINARY ARGS... : RxT -> R ranks (mpirun when R > 1) with --threads T (omitted for T = 1,
# so that an older binary runs too).
run() {
  local layout=$1; shift
  local ranks=${layout%x*} threads=${layout#*x} cmd=("$@")
  [ "$threads" = 1 ] || cmd+=(--threads "$threads")
  if [ "$ranks" = 1 ]; then "${cmd[@]}"; else mpirun --oversubscribe -np "$ranks" "${cmd[@]}"; fi
}

echo "== solver speed, $(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores, deflect $("$deflect" --version)"

if [[ " $parts " == *" impact3d "* ]]; then
  echo "== impact3d (LAMMPS MACHDYN's sphere into plate, 36,974 particles, to 6 us)"; load
  LMP=$LMP LAYOUTS="1x1 2x1 1x2" RANKS="1 2" REPEAT=$repeat bench/impact3d_lammps.sh "$deflect"
fi

if [[ " $parts " == *" shock3d "* ]]; then
  echo "== shock3d geometry (16,000 particles, ~258 neighbours in the support), 1 core"; load
  out=$("$deflect" verify sod --config bench/configs/shock3d_like_lammps.json --json | tail -n 1)
  read -r d_updates d_steps d_wall < <(/usr/bin/python3 -c "import json,sys; d=json.loads(sys.argv[1]); print(d['particle_updates_per_second'], d['steps'], d['wall_seconds'])" "$out")
  echo "deflect 1x1: $d_updates particle-updates/s over $d_steps steps ($d_wall s)"
  # The same geometry at LAMMPS's time step (dt / spacing = 0.05): equal work per step, since a skin
  # list then lasts as many steps in both codes.
  out=$("$deflect" verify sod --config bench/configs/shock3d_equal_step.json --json | tail -n 1)
  read -r e_updates e_steps e_rebuilds e_wall < <(/usr/bin/python3 -c "import json,sys; d=json.loads(sys.argv[1]); print(d['particle_updates_per_second'], d['steps'], d['pair_rebuilds'], d['wall_seconds'])" "$out")
  echo "deflect 1x1 at LAMMPS's time step: $e_updates particle-updates/s over $e_steps steps, $e_rebuilds list builds ($e_wall s)"
  shock3d=${LAMMPS_SHOCK3D:-}
  if [ -z "$shock3d" ] && ls "$PEERS_BUILD"/lammps_*.orig.tar.xz > /dev/null 2>&1; then
    tarball=$(ls "$PEERS_BUILD"/lammps_*.orig.tar.xz | head -n 1)
    top=$( (tar tJf "$tarball" || true) | head -n 1 | cut -d/ -f1)
    tar xJf "$tarball" -C "$work" "$top/examples/PACKAGES/sph/shock_tube" 2> /dev/null || true
    shock3d=$(ls "$work/$top"/examples/PACKAGES/sph/shock_tube/*shock3d* 2> /dev/null | head -n 1 || true)
  fi
  if [ -x "$LMP" ] && [ -n "$shock3d" ] && [ -f "$shock3d" ]; then
    grep -v -E '^(dump|undump|dump_modify)' "$shock3d" > "$work/in.shock3d"
    (cd "$work" && "$LMP" -in in.shock3d -log none > lammps_shock.out)
    read -r seconds steps atoms < <(grep -m1 "^Loop time" "$work/lammps_shock.out" | awk '{print $4, $9, $12}')
    /usr/bin/python3 -c "
import sys
d, sec, steps, atoms, e = map(float, sys.argv[1:])
l = steps * atoms / sec
print(f'LAMMPS SPH 1 rank: {l:.3g} particle-updates/s ({int(steps)} steps, {int(atoms)} atoms)')
print(f'shock3d, 1 core: deflect / LAMMPS particle-updates/s = {d / l:.2f} (> 1: deflect faster)')
print(f'shock3d, 1 core, at equal time steps: deflect / LAMMPS particle-updates/s = {e / l:.2f}')" "$d_updates" "$seconds" "$steps" "$atoms" "$e_updates"
  else
    echo "LAMMPS shock3d: skipped (no $LMP or no shock3d input; set LAMMPS_SHOCK3D)"
  fi
fi

if [[ " $parts " == *" coarse "* ]]; then
  echo "== coarse inverse test (configs/inverse_test_coarse.json to t = 1.5 ms, full solid physics)"; load
  /usr/bin/python3 - configs/inverse_test_coarse.json "$work/coarse.json" <<'PY'
import json, os, sys
config = json.load(open(sys.argv[1]))
config["controls"]["t_end_s"] = 0.0015
config.pop("campaign", None)
shape = config["problem"]["shape"]
shape["file"] = os.path.abspath(shape["file"])
json.dump(config, open(sys.argv[2], "w"))
PY
  rows=()
  for rep in $(seq "$repeat"); do
    for layout in 1x1 2x1 1x2; do
      run "$layout" "$deflect" solve "$work/coarse.json" --out "$work/coarse-new-$layout-$rep" > /dev/null
      rows+=("deflect $layout $work/coarse-new-$layout-$rep")
      if [ -n "$base" ] && [ "${layout#*x}" = 1 ]; then
        run "$layout" "$base" solve "$work/coarse.json" --out "$work/coarse-base-$layout-$rep" > /dev/null
        rows+=("base $layout $work/coarse-base-$layout-$rep")
      fi
    done
  done
  /usr/bin/python3 - "${rows[@]}" <<'PY'
import csv, json, sys
runs = {}
for spec in sys.argv[1:]:
    code, layout, path = spec.split(" ", 2)
    r = json.load(open(f"{path}/result.json"))
    with open(f"{path}/history.h5.csv") as f:
        table = list(csv.reader(f))
    wall_column = [h.split(" [")[0] for h in table[0]].index("wall_time")
    loop = float(table[-1][wall_column]) - float(table[1][wall_column])
    ranks, threads = map(int, layout.split("x"))
    runs.setdefault((code, layout), []).append(dict(code=code, layout=layout, cores=ranks * threads, wall=r["wall_time_s"],
                                                    loop=loop, steps=r["steps"], particles=r["particles"],
                                                    dv=r["metrics"]["delta_v_m_s"]))
rows = []
for key, group in runs.items():
    group.sort(key=lambda r: r["wall"])
    median = group[len(group) // 2]
    median["spread"] = f"{group[0]['wall']:.2f}-{group[-1]['wall']:.2f} s over {len(group)}"
    rows.append(median)
print("wall: result.json's wall_time_s (set-up and output included, as the issue's 2.15e5 figure); loop: the stepping")
print("loop alone (history wall_time, first row to last); medians of the runs")
print(f"{'binary':8} {'layout':>6} {'particles':>9} {'steps':>5} {'wall [s]':>8} {'updates/s':>10} {'per core':>9} "
      f"{'efficiency':>10} {'loop [s]':>8} {'loop eff.':>9}  delta_v [m/s]       wall spread")
for r in rows:
    r["updates"] = r["particles"] * r["steps"] / r["wall"]
    serial = next(s for s in rows if s["code"] == r["code"] and s["cores"] == 1)
    eff = serial["wall"] / (r["wall"] * r["cores"])
    loop_eff = serial["loop"] / (r["loop"] * r["cores"])
    print(f"{r['code']:8} {r['layout']:>6} {r['particles']:>9} {r['steps']:>5} {r['wall']:>8.2f} {r['updates']:>10.3g} "
          f"{r['updates'] / r['cores']:>9.3g} {eff:>10.2f} {r['loop']:>8.2f} {loop_eff:>9.2f}  {r['dv']:.15g} {r['spread']}")
for r in rows:
    if r["code"] != "deflect":
        continue
    before = next((b for b in rows if b["code"] == "base" and b["layout"] == r["layout"]), None)
    if before:
        print(f"{r['layout']}: deflect / base updates/s = {r['updates'] / before['updates']:.2f}; "
              f"delta_v relative difference {abs(r['dv'] - before['dv']) / abs(before['dv']):.2e}")
print("(the issue's reference figure before this work: 2.15e5 particle-updates/s on 1 core)")
PY
fi

if [[ " $parts " == *" sedov "* ]]; then
  echo "== Sedov 3D, 46^3 = 97,336 particles, 40 steps (bench/configs/sedov_100k.json)"; load
  sedov_rows=()
  for rep in $(seq "$repeat"); do
    for layout in 1x1 2x1 1x2; do
      out=$(run "$layout" "$deflect" verify sedov --config bench/configs/sedov_100k.json --json | tail -n 1)
      sedov_rows+=("$layout $(/usr/bin/python3 -c "import json,sys; d=json.loads(sys.argv[1]); print(d['wall_seconds'], d['steps'], d['particles'])" "$out")")
    done
  done
  /usr/bin/python3 - "${sedov_rows[@]}" <<'PY'
import sys
runs = {}
for text in sys.argv[1:]:
    layout, wall, steps, n = text.split()
    runs.setdefault(layout, []).append((float(wall), float(steps), float(n)))
median = {k: sorted(v)[len(v) // 2] for k, v in runs.items()}
serial = median["1x1"][0]
for layout, cores in (("1x1", 1), ("2x1", 2), ("1x2", 2)):
    wall, steps, n = median[layout]
    walls = sorted(w for w, _, _ in runs[layout])
    print(f"sedov {layout}: {wall / steps * 1e3:.1f} ms/step, {n * steps / wall:.3g} particle-updates/s, "
          f"{n * steps / wall / cores:.3g} per core, parallel efficiency {serial / (wall * cores):.2f} "
          f"(median of {len(walls)}: {walls[0]:.2f}-{walls[-1]:.2f} s)")
PY
fi

if [[ " $parts " == *" bins "* ]]; then
  REPEAT=$repeat bench/time_bins.sh "$deflect"
fi
