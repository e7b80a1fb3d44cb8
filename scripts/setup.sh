#!/usr/bin/env bash
# Installs what vdbmesh needs from Debian's archive (only what is missing), then configures and
# builds in Release into ./build. Safe to run again.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(build-essential cmake pkg-config libopenvdb-dev libboost-iostreams-dev libtbb-dev
  libeigen3-dev libgtest-dev zlib1g-dev libinsighttoolkit5-dev libopenvdb-tools
  libexodusii-dev libnetcdf-dev netcdf-bin gmsh calculix-ccx python3-vtk9 python3-nibabel
  python3-pydicom python3-openvdb libdeal.ii-dev admesh)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null; then SUDO=sudo; else
      echo "setup: error: need root to install: ${missing[*]}" >&2; exit 1; fi
  else SUDO=; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq || { echo "setup: error: apt-get update failed (no package archive?)" >&2; exit 1; }
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/tmp/vdbmesh-apt.log 2>&1 || {
    echo "setup: error: apt-get install failed for: ${missing[*]} (see /tmp/vdbmesh-apt.log)" >&2; exit 1; }
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)"
