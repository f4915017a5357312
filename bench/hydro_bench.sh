#!/usr/bin/env bash
# Hydro throughput of deflect's SPH core, serial and on 2 MPI ranks, and side by side with
# LAMMPS's SPH package on its shock3d example at the same particle and neighbour count.
# Usage: bench/hydro_bench.sh [path/to/deflect]   (LMP=/path/to/lmp with the SPH package, optional)
set -euo pipefail
cd "$(dirname "$0")/.."
deflect=${1:-build/deflect}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
field() { /usr/bin/python3 -c "import json,sys; d=json.loads(sys.stdin.read().strip().splitlines()[-1]); print(d['$1'])"; }

run_deflect() {  # problem config ranks -> prints "updates_per_s neighbours steps wall particles"
  local problem=$1 config=$2 ranks=$3 out
  if [ "$ranks" = 1 ]; then out=$("$deflect" verify "$problem" --config "$config" --json)
  else out=$(mpirun --oversubscribe -np "$ranks" "$deflect" verify "$problem" --config "$config" --json); fi
  echo "$(echo "$out" | field particle_updates_per_second) $(echo "$out" | field mean_neighbours)" \
       "$(echo "$out" | field steps) $(echo "$out" | field wall_seconds) $(echo "$out" | field particles)"
}

echo "== deflect: 3D Sedov blast, ~10^5 particles (cubic spline, summation density pass + force pass = 1 derivative evaluation per step)"
read -r u1 nb1 s1 w1 n1 < <(run_deflect sedov bench/configs/sedov_100k.json 1)
read -r u2 nb2 s2 w2 n2 < <(run_deflect sedov bench/configs/sedov_100k.json 2)
/usr/bin/python3 - "$u1" "$nb1" "$s1" "$w1" "$n1" "$u2" "$s2" "$w2" <<'PY'
import sys
u1, nb, s1, w1, n, u2, s2, w2 = map(float, sys.argv[1:])
print(f"particles {int(n)}, mean neighbours {nb:.1f}, derivative evaluations per step 1")
print(f"1 rank : {u1:.3g} particle-updates/s ({u1:.3g} per core), {w1/s1*1e3:.1f} ms/step over {int(s1)} steps")
print(f"2 ranks: {u2:.3g} particle-updates/s ({u2/2:.3g} per core), {w2/s2*1e3:.1f} ms/step; parallel efficiency {u2/(2*u1):.2f}")
PY

echo "== side by side: shock tube with 16,000 particles and ~268 neighbours"
read -r d1 dnb ds dw dn < <(run_deflect sod bench/configs/shock3d_like_lammps.json 1)
echo "deflect 1 rank: $d1 particle-updates/s, mean neighbours $dnb, $dn particles"
LMP=${LMP:-}
if [ -z "$LMP" ] || [ ! -x "$LMP" ]; then
  echo "LAMMPS: skipped (set LMP to an lmp binary built with the SPH package; see bench/README.md)"
  exit 0
fi
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
src=${LAMMPS_SHOCK3D:-}
if [ -z "$src" ] || [ ! -f "$src" ]; then echo "LAMMPS: set LAMMPS_SHOCK3D to examples/PACKAGES/sph/shock_tube/shock3d.lmp"; exit 0; fi
# Same input without dumps (I/O is not what is measured).
grep -v -E '^(dump|undump|dump_modify)' "$src" > "$work/in.shock3d"
(cd "$work" && "$LMP" -in in.shock3d -log none > lammps.out)
loop=$(grep -m1 "^Loop time" "$work/lammps.out" | awk '{print $4, $9, $12}')
read -r seconds steps atoms <<< "$loop"
neigh=$(grep -m1 "Neighbors/atom\|Ave neighs/atom" "$work/lammps.out" | awk '{print $NF}')
/usr/bin/python3 - "$seconds" "$steps" "$atoms" "$neigh" "$d1" <<'PY'
import sys
sec, steps, atoms, neigh, d = map(float, sys.argv[1:])
l = steps * atoms / sec
print(f"LAMMPS SPH 1 rank: {l:.3g} particle-updates/s, {int(atoms)} atoms, {neigh:.0f} neighbours/atom as LAMMPS reports them (its list includes a 0.5 skin)")
print(f"ratio deflect / LAMMPS = {d/l:.2f}")
PY
