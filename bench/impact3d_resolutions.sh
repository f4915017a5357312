#!/usr/bin/env bash
# The impact3d plate problem (bench/configs/impact3d.json, LAMMPS bench/peers/in.machdyn_ulsph_impact3d)
# in both codes at three lattice spacings, to see whether the gap between them closes with
# resolution: v_proj and v_plate at t = 6 us, the gap, and each code's change per halving.
# deflect runs 1 rank x 2 threads, LAMMPS 2 ranks. deflect's history has a row at t = 6 us exactly;
# LAMMPS runs a fixed step count of its adaptive time step, so it runs ~15 % past 6 us and its
# thermo rows (every 50 steps) are interpolated linearly to 6 us.
#
# Usage: bench/impact3d_resolutions.sh [path/to/deflect]
#   DXS="0.001 0.0005 0.00025"   lattice spacings [m]
#   LMP=/path/to/lmp_smd          LAMMPS with MACHDYN (bench/peers/build-lammps-machdyn.sh)
# Cost on 2 cores: under 1 min at 1 and 0.5 mm, about 9 min at 0.25 mm (266,690 particles).
set -euo pipefail
cd "$(dirname "$0")/.."
deflect=${1:-build/deflect}
dxs=${DXS:-"0.001 0.0005 0.00025"}
LMP=${LMP:-${PEERS_BUILD:-/var/tmp/peers-build}/lammps-build/lmp_smd}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
[ -x "$deflect" ] || { echo "no deflect executable at $deflect" >&2; exit 1; }
[ -x "$LMP" ] || { echo "no LAMMPS MACHDYN build at $LMP (bench/peers/build-lammps-machdyn.sh)" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp bench/peers/in.machdyn_ulsph_impact3d "$work/"
echo "== $(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores, load average: $(cut -d' ' -f1-3 /proc/loadavg)"
specs=()
for dx in $dxs; do
  config="$work/impact3d-$dx.json"
  # Fixed h = 1.005 dx (support 2.01 dx, LAMMPS's kernel diameter), as in the 0.5 mm config.
  /usr/bin/python3 - bench/configs/impact3d.json "$config" "$dx" <<'PY'
import json, sys
config = json.load(open(sys.argv[1]))
dx = float(sys.argv[3])
config["problem"]["spacing_m"] = dx
config["numerics"]["h_min_m"] = 1.005 * dx
config["numerics"]["h_max_m"] = 1.005 * dx * (1 + 1e-9)
json.dump(config, open(sys.argv[2], "w"), indent=1)
PY
  steps=$(/usr/bin/python3 -c "print(round(460 * 0.0005 / $dx))")
  echo "dx = $dx m: deflect to 6 us, LAMMPS $steps steps"
  "$deflect" solve "$config" --out "$work/deflect-$dx" --threads 2 > "$work/deflect-$dx.log" 2>&1 ||
    { tail -20 "$work/deflect-$dx.log" >&2; exit 1; }
  (cd "$work" && mpirun --allow-run-as-root --oversubscribe -np 2 "$LMP" -in in.machdyn_ulsph_impact3d \
     -var steps "$steps" -var dx "$dx" -log none > "lammps-$dx.log" 2>&1) || { tail -20 "$work/lammps-$dx.log" >&2; exit 1; }
  specs+=("$dx $work/deflect-$dx $work/lammps-$dx.log")
done
echo "== done $(date -u '+%H:%M UTC'), load average: $(cut -d' ' -f1-3 /proc/loadavg)"

/usr/bin/python3 - "${specs[@]}" <<'PY'
import csv, json, re, sys

T = 6e-6  # [s]

def deflect(out):
    with open(f"{out}/history.h5.csv") as f:
        table = list(csv.reader(f))
    names = [h.split(" [")[0] for h in table[0]]
    rows = [dict(zip(names, map(float, r))) for r in table[1:]]
    last = rows[-1]
    assert abs(last["time"] - T) < 1e-12, last["time"]
    ms = 1e3 * (last["wall_time"] - rows[0]["wall_time"]) / (last["step"] - rows[0]["step"])
    return dict(particles=json.load(open(f"{out}/result.json"))["particles"], v_proj=last["projectile_velocity"],
                v_plate=last["plate_velocity"], ms=ms)

def lammps(log):
    text = open(log).read()
    loop = re.search(r"Loop time of ([\d.eE+-]+) on \d+ procs for (\d+) steps with (\d+) atoms", text)
    header = re.search(r"^\s*Step f_dtfix Dt KinEng c_nnave v_xfront v_xplate v_vproj v_vplate\s*$", text, re.M)
    thermo = [list(map(float, l.split())) for l in text[header.end():loop.start()].strip().splitlines()
              if len(l.split()) == 9]
    for a, b in zip(thermo, thermo[1:]):
        if a[1] <= T <= b[1]:
            w = (T - a[1]) / (b[1] - a[1])
            return dict(particles=int(loop.group(3)), v_proj=a[7] + w * (b[7] - a[7]), v_plate=a[8] + w * (b[8] - a[8]),
                        ms=1e3 * float(loop.group(1)) / int(loop.group(2)), between=(a[1], b[1]), t_end=thermo[-1][1])
    raise SystemExit(f"{log}: LAMMPS did not reach t = 6 us (last thermo row at {thermo[-1][1]:.4g} s)")

rows = []
for spec in sys.argv[1:]:
    dx, d_out, l_log = spec.split(" ")
    rows.append((float(dx), deflect(d_out), lammps(l_log)))
print("\nimpact3d at t = 6 us (2 cores: deflect 1 rank x 2 threads, LAMMPS 2 ranks)")
print(f"{'dx [mm]':>7} {'particles':>9} {'v_proj deflect':>14} {'LAMMPS':>8} {'gap':>6} {'v_plate deflect':>15} {'LAMMPS':>8} "
      f"{'gap':>6}  {'ms/step deflect / LAMMPS':>24}  LAMMPS interpolated between t [us]")
for dx, d, l in rows:
    print(f"{dx * 1e3:7.3f} {d['particles']:>9} {d['v_proj']:>14.1f} {l['v_proj']:>8.1f} {d['v_proj'] - l['v_proj']:>6.1f} "
          f"{d['v_plate']:>15.1f} {l['v_plate']:>8.1f} {d['v_plate'] - l['v_plate']:>6.1f}  {d['ms']:>12.1f} / {l['ms']:<9.1f}  "
          f"{l['between'][0] * 1e6:.3f}-{l['between'][1] * 1e6:.3f}")
for name, pick in (("deflect", 1), ("LAMMPS", 2)):
    moves = [f"{a[0] * 1e3:g} -> {b[0] * 1e3:g} mm: v_proj {b[pick]['v_proj'] - a[pick]['v_proj']:+.1f}, "
             f"v_plate {b[pick]['v_plate'] - a[pick]['v_plate']:+.1f} m/s" for a, b in zip(rows, rows[1:])]
    print(f"{name} per halving: " + "; ".join(moves))
PY
