#!/usr/bin/env bash
# The ParaView check of docs/output.md: a short impact run (configs/demo_tiny.json with snapshots)
# opened with Debian's ParaView (pvbatch under xvfb-run) by paraview_open.py, and the control that
# the same check fails on the topology ParaView's XDMF3 reader cannot build cells from.
# Usage: paraview_test.sh DEFLECT SOURCE_DIR WORK_DIR. Exit 77 (CTest SKIP) when pvbatch is absent.
set -euo pipefail
deflect=$1 source_dir=$2 work=$3
for tool in pvbatch xvfb-run; do
  if ! command -v "$tool" >/dev/null; then
    echo "SKIP: $tool is not installed (Debian packages paraview, python3-paraview, xvfb; scripts/install-deps.sh)"
    exit 77
  fi
done
rm -rf "$work" && mkdir -p "$work"
# demo_tiny, 2 ms instead of 5 (the check needs a snapshot after the impact, not the whole run).
/usr/bin/python3 - "$source_dir/configs/demo_tiny.json" "$work/run.json" <<'PY'
import json, os, sys
spec = json.load(open(sys.argv[1]))
shape = spec["problem"]["shape"]
shape["file"] = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(sys.argv[1]))), shape["file"])
spec["controls"].update({"t_end_s": 0.002, "snapshot_interval_s": 0.001})
json.dump(spec, open(sys.argv[2], "w"))
PY
"$deflect" solve "$work/run.json" --out "$work/run" > "$work/solve.log" 2>&1 || { cat "$work/solve.log"; exit 1; }
xdmf=$(ls "$work"/run/snapshots/snap_*.xdmf | tail -1)
echo "opening $xdmf"
# Mesa's software rasteriser, chosen outright, and a retry: on Xvfb, pvbatch 5.11 fails to create its
# render window (GLXBadContext, SIGABRT) in roughly one start in ten, before it has read anything.
# Only that failure is retried; a check that ran and failed ends the test.
run_pvbatch() {
  local log="$work/pvbatch.log"
  for attempt in 1 2 3 4; do
    set +e
    LIBGL_ALWAYS_SOFTWARE=1 timeout 300 xvfb-run -a -s "-screen 0 640x480x24" pvbatch "$@" > "$log" 2>&1
    local status=$?
    set -e
    if grep -q "PARAVIEW-CHECK" "$log" || ! grep -q "CreateAWindow\|GLXBadContext" "$log"; then
      grep -v "^[[:space:]]*[0-9]\+[[:space:]]\+0x" "$log"
      return $status
    fi
    echo "pvbatch could not open its render window (attempt $attempt); starting it again"
  done
  cat "$log"
  return 1
}
run_pvbatch "$source_dir/tests/viewer/paraview_open.py" "$xdmf" "$work/snapshot.png"

# Control: the topology without its connectivity DataItem (what deflect wrote before) draws nothing.
control="${xdmf%.xdmf}_no_connectivity.xdmf"
/usr/bin/python3 - "$xdmf" "$control" <<'PY'
import re, sys
text = open(sys.argv[1]).read()
text, count = re.subn(r'(<Topology [^>]*)>\s*<DataItem[^<]*</DataItem>\s*</Topology>', r'\1/>', text)
assert count == 1, "no Topology DataItem to strip"
open(sys.argv[2], "w").write(text)
PY
run_pvbatch "$source_dir/tests/viewer/paraview_open.py" "$control" "$work/control.png" --expect-empty
