#!/usr/bin/env bash
# Recovery benchmark: the hidden-truth inverse test of `deflect demo` repeated for several truths
# (strong and weak rock, low and high porosity) at the demo resolution. Prints, per truth: runs used,
# successful runs, success rate per scan, whether every successful range brackets the truth, and the
# simulated time saved by early stopping. Usage: bench/recovery.sh [deflect binary] [output folder]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
deflect="${1:-$here/build/deflect}"
out="${2:-$here/bench-out/recovery}"
mkdir -p "$out"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1

# name  Y_s0  Y_d0  G_s0  G_d0  neg_P_min  neg_Pd_min  porosity   [Pa, Pa, Pa, Pa, Pa, Pa, 1]
truths=(
  "weak-porous       3e6 3e4 3e9  3e7 1e5 30  0.30"
  "strong-dense      3e7 3e5 2e10 1e8 1e6 100 0.10"
  "weak-very-porous  3e5 3e3 3e8  3e6 1e4 10  0.50"
  "strong-porous     3e7 1e5 1e10 1e8 1e6 100 0.45"
  "weak-dense        3e5 3e3 3e8  3e6 1e4 10  0.10"
  "middle            3e6 1e4 3e9  1e7 1e5 30  0.25"
  "strong-very-porous 5e7 5e5 2e10 2e8 3e6 300 0.55"
  "weakest-dense     2e5 500 2e8  3e6 3e3 3   0.15"
)
for line in "${truths[@]}"; do
  read -r name ys yd gs gd pm pdm phi <<<"$line"
  /usr/bin/python3 - "$here/configs/demo.json" "$out/$name.json" "$name" "$ys" "$yd" "$gs" "$gd" "$pm" "$pdm" "$phi" <<'PY'
import json, sys
src, dst, name, *values = sys.argv[1:]
doc = json.load(open(src))
axes = ["Y_s0_Pa", "Y_d0_Pa", "G_s0_Pa", "G_d0_Pa", "neg_P_min_Pa", "neg_Pd_min_Pa", "porosity"]
doc["truth"]["parameters"] = {a: float(v) for a, v in zip(axes, values)}
doc["truth"]["description"] = "recovery benchmark truth '" + name + "'"
doc["campaign"]["name"] = "recovery-" + name
# Shape paths are relative to the repository; the generated config lives elsewhere.
doc["problem"]["shape"]["file"] = sys.argv[1].rsplit("/configs/", 1)[0] + "/" + doc["problem"]["shape"]["file"]
json.dump(doc, open(dst, "w"), indent=2)
PY
  echo "== truth $name" >&2
  "$deflect" demo --config "$out/$name.json" --out "$out/$name" --fresh > "$out/$name.log" 2>&1 || echo "demo failed for $name (see $out/$name.log)" >&2
done

/usr/bin/python3 - "$out" "${truths[@]}" <<'PY'
import json, sys, os
out = sys.argv[1]
totals = dict(truths=0, bracketed=0, pairs=0, pairs_possible=0, inside=0, edges=0, confirmed=0, inside_outer=0,
              bracketed_outer=0)
print(f"{'truth':18} {'dV_obs [m/s]':>12} {'runs':>5} {'succ':>5} {'rate':>6} {'per-scan successes/runs':28} {'brackets truth':>15} {'nearest':>8} {'saved [s]':>9} {'wall [s]':>8}")
for line in sys.argv[2:]:
    name = line.split()[0]
    path = os.path.join(out, name, "demo_summary.json")
    if not os.path.exists(path):
        print(f"{name:18} (no summary: the demo failed)"); continue
    s = json.load(open(path))
    scans = " ".join(f"{c['successes']}/{c['runs']}" for c in s["scans"])
    outside = [c["axis"] for c in s["truth_checks"] if not c["inside"]]
    bracket = "yes" if s["truth_inside_ranges"] else ("no: " + ",".join(outside) if s["truth_checks"] else "no successes")
    rate = s["successes"] / s["runs"] if s["runs"] else 0
    nearest = s["nearest_success_distance"]
    print(f"{name:18} {s['observed_delta_v_m_s']:12.4g} {s['runs']:5d} {s['successes']:5d} {rate:6.1%} {scans:28} {bracket:>15} "
          f"{(nearest if nearest is not None else float('nan')):8.3f} {s['simulated_time_saved_s']:9.4f} {s['wall_time_s']:8.0f}")
    totals["truths"] += 1
    totals["bracketed"] += 1 if s["truth_inside_ranges"] else 0
    totals["bracketed_outer"] += 1 if s.get("truth_inside_outer_ranges") else 0
    for c in s["truth_checks"]:
        if not c["inside"] and "outer_min" in c:
            print(f"{'':18}   {c['axis']}: truth {c['truth']:.4g} outside the sampled [{c['successful_min']:.4g}, "
                  f"{c['successful_max']:.4g}], edge brackets [{c['outer_min']:.4g}, {c['outer_max']:.4g}]: "
                  f"{'inside' if c['inside_outer'] else 'OUTSIDE'}")
    for c in s["truth_checks"]:
        totals["pairs"] += 1
        totals["inside"] += 1 if c["inside"] else 0
        totals["inside_outer"] += 1 if c.get("inside_outer") else 0
        for side in ("min_edge", "max_edge"):
            if c.get(side):
                totals["edges"] += 1
                totals["confirmed"] += 1 if c[side] == "success" else 0
    totals["pairs_possible"] += 7
print(f"(truth, parameter) pairs inside the successful range: {totals['inside']} of {totals['pairs_possible']}; "
      f"truths bracketed on all seven: {totals['bracketed']} of {totals['truths']}; "
      f"edge runs that confirmed their edge (successes): {totals['confirmed']} of {totals['edges']}")
print(f"inside the tested edge brackets (deflect demo's 'edge brackets'): {totals['inside_outer']} of {totals['pairs_possible']} "
      f"pairs; truths inside every bracket: {totals['bracketed_outer']} of {totals['truths']}")
PY
