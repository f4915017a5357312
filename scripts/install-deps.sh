#!/usr/bin/env bash
# Installs every Debian package that deflect's build, tests and benchmarks need.
# Idempotent: apt-get skips what is already installed.
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

BUILD_PACKAGES=(
  build-essential cmake pkg-config git
  libeigen3-dev
  libopenmpi-dev openmpi-bin
  libhdf5-openmpi-dev
  nlohmann-json3-dev
  libsqlite3-dev sqlite3
  catch2
  libcli11-dev
  libnanoflann-dev
  libtinyobjloader-dev
)
# Reference implementations used by the fixture generator and the HDF5 readers in tests.
REFERENCE_PACKAGES=(python3-numpy python3-scipy python3-sklearn python3-h5py)
# pandas: the tests read the campaign database the way a user's notebook does.
REFERENCE_PACKAGES+=(python3-pandas)
# PySPH: the colliding-rings peer of bench/rings_pysph.sh (its examples/solid_mech/rings.py).
REFERENCE_PACKAGES+=(python3-pysph)
# The Slurm launcher's test cluster (scripts/slurm-local.sh) and the headless browser of the report test.
REFERENCE_PACKAGES+=(slurm-wlm munge chromium)
# The viewer test: ParaView opens a run's XDMF off-screen (pvbatch under xvfb-run, which needs xauth).
REFERENCE_PACKAGES+=(paraview python3-paraview xvfb xauth)

missing=()
for p in "${BUILD_PACKAGES[@]}" "${REFERENCE_PACKAGES[@]}" ${DEFLECT_EXTRA_PACKAGES:-}; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}"
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "install-deps: all packages present"
fi
