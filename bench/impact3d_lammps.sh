#!/usr/bin/env bash
# deflect side by side with LAMMPS MACHDYN (Smooth Mach Dynamics, updated-Lagrangian SPH) on LAMMPS's
# impact3d problem: a steel sphere (r = 5 mm) at 3.1 km/s into a 2 mm aluminium plate, one simple-cubic
# lattice dx = 0.5 mm, 36,974 particles, to t = 6 us. deflect runs bench/configs/impact3d.json
# (problem "sphere_plate"), LAMMPS bench/peers/in.machdyn_ulsph_impact3d, each on 1 and 2 ranks.
#
# Usage: bench/impact3d_lammps.sh [path/to/deflect]
#   LMP=/path/to/lmp_smd     LAMMPS built with MACHDYN (default: the path bench/peers/build-lammps-machdyn.sh
#                            builds, $PEERS_BUILD/lammps-build/lmp_smd with PEERS_BUILD=/var/tmp/peers-build)
#   RANKS="1 2"              LAMMPS rank counts to run
#   LAYOUTS="1x1 2x1 1x2"    deflect layouts, ranks x threads per rank (compared with LAMMPS on as many cores)
#   REPEAT=1                 runs of each code and layout, interleaved; the table shows each one's median run
#   LAMMPS_STEPS=400         LAMMPS runs a fixed step count; 400 steps of its adaptive dt reach t = 6.00 us
#   CONFIG=bench/configs/impact3d.json, LAMMPS_DX=0.0005   another resolution (both must agree)
#
# Timed is the stepping loop only: for LAMMPS its "Loop time"; for deflect the history's wall_time at the
# last row minus that at the t = 0 row (written after the set-up and the first derivative evaluation).
set -euo pipefail
cd "$(dirname "$0")/.."
deflect=${1:-build/deflect}
ranks_list=${RANKS:-"1 2"}
layouts=${LAYOUTS:-"1x1 2x1 1x2"}
repeat=${REPEAT:-1}
lammps_steps=${LAMMPS_STEPS:-400}
config=${CONFIG:-bench/configs/impact3d.json}
lammps_dx=${LAMMPS_DX:-0.0005}
LMP=${LMP:-${PEERS_BUILD:-/var/tmp/peers-build}/lammps-build/lmp_smd}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
[ -x "$deflect" ] || { echo "no deflect executable at $deflect (build it, or pass its path)" >&2; exit 1; }

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# ranks usage_file command... : runs serially for 1 rank, under mpirun otherwise, and writes the
# process tree's CPU seconds and wall seconds to usage_file (a shared machine gives a job less than
# its cores: CPU / (wall x ranks) says how much it got).
launch() {
  local ranks=$1 usage=$2; shift 2
  local cmd=("$@")
  [ "$ranks" = 1 ] || cmd=(mpirun --allow-run-as-root --oversubscribe -np "$ranks" "$@")
  /usr/bin/python3 -c '
import resource, subprocess, sys, time
start = time.monotonic()
code = subprocess.run(sys.argv[2:]).returncode
wall = time.monotonic() - start
u = resource.getrusage(resource.RUSAGE_CHILDREN)
open(sys.argv[1], "w").write(f"{u.ru_utime + u.ru_stime} {wall}\n")
sys.exit(code)' "$usage" "${cmd[@]}"
}

echo "== $(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores, load average: $(cut -d' ' -f1-3 /proc/loadavg)"
rows=()
have_lammps=0
[ -x "$LMP" ] && have_lammps=1 && cp bench/peers/in.machdyn_ulsph_impact3d "$work/"
for rep in $(seq "$repeat"); do
  for layout in $layouts; do
    ranks=${layout%x*} threads=${layout#*x}
    out="$work/deflect-$layout-$rep"
    launch "$ranks" "$out.usage" "$deflect" solve "$config" --out "$out" --threads "$threads" > "$out.log" 2>&1 ||
      { cat "$out.log" >&2; exit 1; }
    rows+=("deflect ${ranks}x$threads $out")
  done
  [ "$have_lammps" = 1 ] || continue
  for ranks in $ranks_list; do
    log="$work/lammps-$ranks-$rep.log"
    (cd "$work" && launch "$ranks" "$log.usage" "$LMP" -in in.machdyn_ulsph_impact3d -var steps "$lammps_steps" -var dx "$lammps_dx" -log none) \
      > "$log" 2>&1 || { tail -30 "$log" >&2; exit 1; }
    rows+=("lammps ${ranks}x1 $log")
  done
done
if [ "$have_lammps" = 1 ]; then
  :
else
  echo "LAMMPS: no MACHDYN build at $LMP; build it with bench/peers/build-lammps-machdyn.sh (Debian's source"
  echo "        package, ~5-20 min on 2 cores, once) or set LMP. Running deflect only."
fi

/usr/bin/python3 - "$have_lammps" "${rows[@]}" <<'PY'
import csv, json, re, sys

def deflect(ranks, out):
    result = json.load(open(f"{out}/result.json"))
    with open(f"{out}/history.h5.csv") as f:
        table = list(csv.reader(f))
    names = [h.split(" [")[0] for h in table[0]]
    rows = [dict(zip(names, map(float, r))) for r in table[1:]]
    first, last = rows[0], rows[-1]
    steps = last["step"] - first["step"]
    loop = last["wall_time"] - first["wall_time"]
    return dict(code="deflect", ranks=ranks, particles=result["particles"],
                neighbours=sum(r["mean_neighbours"] for r in rows) / len(rows),
                evaluations=f"1 (1 pair sweep; {last.get('pair_rebuilds', float('nan')) - first.get('pair_rebuilds', 0):.0f} list builds)",
                steps=int(steps), loop=loop, t=last["time"],
                v_proj=last["projectile_velocity"], v_plate=last["plate_velocity"],
                setup=result["setup"]["particles"])

def lammps(ranks, log):
    text = open(log).read()
    loop = re.search(r"Loop time of ([\d.eE+-]+) on \d+ procs for (\d+) steps with (\d+) atoms", text)
    header = re.search(r"^\s*Step f_dtfix Dt KinEng c_nnave v_xfront v_xplate v_vproj v_vplate\s*$", text, re.M)
    thermo = []
    for line in text[header.end():loop.start()].strip().splitlines():
        fields = line.split()
        if len(fields) == 9:
            thermo.append(list(map(float, fields)))
    builds = re.search(r"Neighbor list builds = (\d+)", text)
    last = thermo[-1]
    return dict(code="LAMMPS", ranks=ranks, particles=int(loop.group(3)),
                neighbours=sum(r[4] for r in thermo) / len(thermo),
                evaluations=f"1 (2 pair sweeps; {builds.group(1) if builds else '?'} list builds)",
                steps=int(loop.group(2)), loop=float(loop.group(1)), t=last[1], v_proj=last[7], v_plate=last[8])

results = []
for spec in sys.argv[2:]:
    code, layout, path = spec.split(" ", 2)
    ranks, threads = map(int, layout.split("x"))
    r = (deflect if code == "deflect" else lammps)(ranks, path)
    r["threads"], r["cores"] = threads, ranks * threads
    results.append(r)
for r, spec in zip(results, sys.argv[2:]):
    path = spec.split(" ", 2)[2]
    cpu, wall = map(float, open(path + ".usage").read().split())
    r["cpu_share"] = cpu / (wall * r["cores"])
    r["cpu_per_step_ms"] = 1e3 * cpu / r["steps"]
    r["per_step_ms"] = 1e3 * r["loop"] / r["steps"]
    r["updates"] = r["particles"] * r["steps"] / r["loop"]

# Each code and layout: the run with the median time per step (REPEAT runs, interleaved), and
# the spread of all its runs.
groups = {}
for r in results:
    groups.setdefault((r["code"], r["ranks"], r["threads"]), []).append(r)
results = []
for key, runs in groups.items():
    runs.sort(key=lambda r: r["per_step_ms"])
    median = runs[len(runs) // 2]
    median["spread"] = f"{runs[0]['per_step_ms']:.1f}-{runs[-1]['per_step_ms']:.1f} ms/step over {len(runs)} runs"
    results.append(median)

d1 = next(r for r in results if r["code"] == "deflect")
peer = next((p for p in results if p["code"] == "LAMMPS"), None)
print(f"deflect set-up: projectile {d1['setup']['projectile']} + plate {d1['setup']['plate']} = {d1['particles']} "
      f"particles; LAMMPS: {peer['particles'] if peer else 'not run'} atoms (36974 at dx = 0.5 mm)")
head = f"{'code':8} {'ranks':>5} {'threads':>7} {'particles':>9} {'mean nb':>7} {'steps':>5} {'t_end [us]':>10} " \
       f"{'ms/step':>8} {'updates/s':>10} {'per core':>9} {'CPU share':>9} {'CPU ms/step':>11} " \
       f"{'v_proj [m/s]':>12} {'v_plate [m/s]':>13}  evaluations/step"
print(head)
for r in results:
    print(f"{r['code']:8} {r['ranks']:>5} {r['threads']:>7} {r['particles']:>9} {r['neighbours']:>7.2f} {r['steps']:>5} "
          f"{r['t'] * 1e6:>10.4f} {r['per_step_ms']:>8.2f} {r['updates']:>10.3g} {r['updates'] / r['cores']:>9.3g} "
          f"{r['cpu_share']:>9.2f} {r['cpu_per_step_ms']:>11.2f} "
          f"{r['v_proj']:>12.1f} {r['v_plate']:>13.1f}  {r['evaluations']}; {r['spread']}")
serial = next((r for r in results if r["code"] == "deflect" and r["cores"] == 1), None)
for r in (r for r in results if r["code"] == "deflect"):
    if serial is not None and r["cores"] > 1:
        print(f"deflect {r['ranks']} rank(s) x {r['threads']} thread(s): parallel efficiency "
              f"{serial['per_step_ms'] / (r['per_step_ms'] * r['cores']):.2f}")
    peer = next((p for p in results if p["code"] == "LAMMPS" and p["cores"] == r["cores"]), None)
    if peer is None:
        continue
    print(f"{r['cores']} core(s), deflect {r['ranks']} rank(s) x {r['threads']} thread(s) vs LAMMPS {peer['ranks']} rank(s): "
          f"LAMMPS / deflect wall time per step = {peer['per_step_ms'] / r['per_step_ms']:.2f} "
          f"(> 1: deflect faster); time to t_end {r['loop']:.1f} s vs {peer['loop']:.1f} s; "
          f"neighbours {r['neighbours']:.2f} vs {peer['neighbours']:.2f}; process CPU per step deflect / LAMMPS = "
          f"{r['cpu_per_step_ms'] / peer['cpu_per_step_ms']:.2f}")
print("ms/step: stepping loop wall time per step; CPU share: the job's CPU seconds / (wall x ranks), below 1 when the"
      " machine is shared; CPU ms/step: the whole process's CPU seconds (set-up included) per step")
if sys.argv[1] == "0":
    print("LAMMPS's published run at dx = 0.5 mm, t = 6 us: v_proj 2774.6 m/s, v_plate 117.3 m/s")
PY
