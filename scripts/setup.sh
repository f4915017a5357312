#!/usr/bin/env bash
# One-step set-up on a fresh Debian 12 machine: Debian packages, then a Release build in build/.
# Safe to run again: packages already present are skipped and the build is incremental.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake --preset release > /dev/null
cmake --build build -j "$(nproc)"
echo "setup: built $(pwd)/build/deflect"
