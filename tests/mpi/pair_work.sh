#!/usr/bin/env bash
# The pair evaluations of a step, summed over ranks, on 1 and 2 ranks: with cross-rank pairs
# evaluated once (numerics.newton_across_ranks, the default) the two ranks evaluate exactly the
# pairs one rank does, no pair lost and none twice; with every cross pair on both ranks they
# evaluate more. Counts of pairs are integers summed exactly, so "exactly" means equal.
set -euo pipefail
deflect=$1; n=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
echo '{"numerics": {"newton_across_ranks": false}}' > "$work/both.json"
evaluated() { tail -n 1 | /usr/bin/python3 -c "import json, sys; print(json.load(sys.stdin)['pairs_evaluated_per_step'])"; }
one=$("$deflect" verify sedov --n "$n" --json | evaluated)
once=$(mpirun --oversubscribe -np 2 "$deflect" verify sedov --n "$n" --json | evaluated)
both=$(mpirun --oversubscribe -np 2 "$deflect" verify sedov --n "$n" --config "$work/both.json" --json | evaluated)
echo "pairs evaluated per step: 1 rank $one; 2 ranks, cross pairs once $once; 2 ranks, cross pairs on both ranks $both"
/usr/bin/python3 - "$one" "$once" "$both" <<'PY'
import sys
one, once, both = map(float, sys.argv[1:])
print(f"2 ranks once / 1 rank = {once / one:.6f}; on both ranks / 1 rank = {both / one:.4f}")
if once != one:
    sys.exit("FAIL: with cross pairs once, 2 ranks evaluate another number of pairs than 1 rank")
if not both > one:
    sys.exit("FAIL: with cross pairs on both ranks, 2 ranks should evaluate the cross pairs twice")
PY
