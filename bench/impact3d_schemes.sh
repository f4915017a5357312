#!/usr/bin/env bash
# Scheme choices on the impact3d plate problem (bench/configs/impact3d.json: LAMMPS MACHDYN's
# sphere-into-plate on the same particles): one numerical choice changed at a time, at each lattice
# spacing, to see which of them move deflect's v_proj and v_plate at t = 6 us, and by how much
# against the change from halving the spacing. The base is the config's choices (those of LAMMPS's
# ulsph: cubic spline with support 2.01 dx and fixed h, continuity density, linear viscosity 1, no
# gradient correction). deflect only; LAMMPS's values at the same spacings come from
# bench/impact3d_resolutions.sh (bench/README.md).
#
# Usage: bench/impact3d_schemes.sh [path/to/deflect]
#   DXS="0.001 0.0005"   lattice spacings [m] (0.00025: 266,690 particles)
#   THREADS=1            threads per run
#   VARIANTS="base ..."  a subset of the variants below
# Cost, measured with two other jobs on the 2 cores: ~5 min for all variants at 1 and 0.5 mm, 21 min
# for three variants at 0.25 mm. The alpha = 2 variants take ~1.55x the steps.
set -euo pipefail
cd "$(dirname "$0")/.."
deflect=${1:-build/deflect}
dxs=${DXS:-"0.001 0.0005"}
threads=${THREADS:-1}
all_variants="base viscosity_linear_2 viscosity_linear_2_quadratic_2 gradient_correction variable_h density_summation wendland_c4 quintic_spline stress_rotation_none"
variants=${VARIANTS:-$all_variants}
[ -x "$deflect" ] || { echo "no deflect executable at $deflect" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "== impact3d scheme variants, $(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores, $threads thread(s) per run, load average: $(cut -d' ' -f1-3 /proc/loadavg)"
for dx in $dxs; do
  for variant in $variants; do
    config="$work/$variant-$dx.json"
    /usr/bin/python3 - bench/configs/impact3d.json "$config" "$dx" "$variant" <<'PY'
import json, sys
config = json.load(open(sys.argv[1]))
dx, variant = float(sys.argv[3]), sys.argv[4]
numerics = config["numerics"]
config["problem"]["spacing_m"] = dx
# Fixed h = 1.005 dx (support 2 h = 2.01 dx, LAMMPS's kernel diameter), as in the 0.5 mm config.
numerics["h_min_m"] = 1.005 * dx
numerics["h_max_m"] = 1.005 * dx * (1 + 1e-9)
if variant == "viscosity_linear_2":
    # LAMMPS's mu uses the support 2h where deflect's uses h: its Q1 = 1 is about deflect's alpha = 2.
    numerics["viscosity"] = {"linear": 2.0, "quadratic": 0.0}
elif variant == "viscosity_linear_2_quadratic_2":
    numerics["viscosity"] = {"linear": 2.0, "quadratic": 2.0}
elif variant == "gradient_correction":
    numerics["correct_velocity_gradient"] = True
elif variant == "variable_h":
    # h = nodes_per_h (m/rho)^(1/3) evolving with the density, instead of fixed.
    del numerics["h_min_m"], numerics["h_max_m"]
elif variant == "density_summation":
    numerics["density"] = "summation"
elif variant == "wendland_c4":
    numerics["kernel"] = "wendland_c4"  # support 2h: the same neighbours
elif variant == "quintic_spline":
    # support 3h: h = 0.67 dx keeps the support at 2.01 dx, the same neighbours
    numerics["kernel"] = "quintic_spline"
    numerics["nodes_per_h"] = 0.8  # the smallest allowed; h itself is held by h_min_m = h_max_m
    numerics["h_min_m"] = 0.67 * dx
    numerics["h_max_m"] = 0.67 * dx * (1 + 1e-9)
elif variant == "stress_rotation_none":
    numerics["stress_rotation"] = "none"
elif variant != "base":
    raise SystemExit(f"unknown variant {variant}")
json.dump(config, open(sys.argv[2], "w"), indent=1)
PY
    if "$deflect" solve "$config" --out "$work/$variant-$dx" --threads "$threads" > "$work/$variant-$dx.log" 2>&1; then
      echo "   $variant at dx = $dx m: ran"
    else
      echo "   $variant at dx = $dx m: FAILED ($(tail -1 "$work/$variant-$dx.log"))"
    fi
  done
done
echo "== done $(date -u '+%H:%M UTC'), load average: $(cut -d' ' -f1-3 /proc/loadavg)"

/usr/bin/python3 - "$work" "$dxs" "$variants" <<'PY'
import csv, json, os, sys
work, dxs, variants = sys.argv[1], sys.argv[2].split(), sys.argv[3].split()
T = 6e-6  # [s]

def read(out):
    path = os.path.join(out, "history.h5.csv")
    if not os.path.exists(path):
        return None
    with open(path) as f:
        table = list(csv.reader(f))
    names = [h.split(" [")[0] for h in table[0]]
    rows = [dict(zip(names, map(float, r))) for r in table[1:] if len(r) == len(names)]
    last = rows[-1]
    result = json.load(open(os.path.join(out, "result.json")))
    if result.get("status") != "finished" or abs(last["time"] - T) > 1e-12:
        return dict(failed=result.get("reason", result.get("status", "?")), t=last["time"])
    return dict(v_proj=last["projectile_velocity"], v_plate=last["plate_velocity"], steps=int(last["step"]))

print(f"{'variant':32} {'dx [mm]':>7} {'steps':>6} {'v_proj [m/s]':>12} {'change':>8} {'v_plate [m/s]':>13} {'change':>8}")
for dx in dxs:
    base = read(os.path.join(work, f"base-{dx}"))
    for variant in variants:
        r = read(os.path.join(work, f"{variant}-{dx}"))
        if r is None or "failed" in r:
            print(f"{variant:32} {float(dx) * 1e3:7.2f}  failed" + (f" at t = {r['t']:.3g} s: {r['failed'][:90]}" if r else ""))
            continue
        dp = r["v_proj"] - base["v_proj"] if base and "v_proj" in base else float("nan")
        dq = r["v_plate"] - base["v_plate"] if base and "v_plate" in base else float("nan")
        print(f"{variant:32} {float(dx) * 1e3:7.2f} {r['steps']:6d} {r['v_proj']:12.1f} {dp:+8.1f} {r['v_plate']:13.1f} {dq:+8.1f}")
PY
