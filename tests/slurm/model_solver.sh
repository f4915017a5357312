#!/bin/bash
# A stand-in for `deflect solve RUN.json --out DIR [--restart]` that keeps the run contract's promises
# about endings, for testing launchers without the cost of a simulation:
#   model_solver.sh SECONDS EXIT_CODE RUN.json --out DIR [--restart]
# works for SECONDS, then writes DIR/result.json {"status": "finished"} and exits 0; with EXIT_CODE != 0
# it exits with that code instead and writes no result.json (a crash). SIGTERM at any time: writes
# DIR/sigterm-received and result.json {"status": "stopped"}, exits 0 (what the solver does after its
# checkpoint).
set -u
seconds="$1"; code="$2"; out="$5"
write_result() {  # status reason
  printf '{"status": "%s", "reason": "%s", "metrics": {"simulated_time_s": null}}\n' "$1" "$2" >"$out/result.json.tmp"
  mv -f "$out/result.json.tmp" "$out/result.json"
}
trap 'date +%s.%N >"$out/sigterm-received"; write_result stopped "SIGTERM"; exit 0' TERM
echo "model solver: $seconds s in $out (pid $$)"
end=$(( $(date +%s%N) + ${seconds%.*} * 1000000000 ))
while [ "$(date +%s%N)" -lt "$end" ]; do sleep 0.1; done
if [ "$code" -ne 0 ]; then echo "model solver: failing with exit $code"; exit "$code"; fi
write_result finished "reached t_end"
