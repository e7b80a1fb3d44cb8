#!/usr/bin/env bash
# The library installs with a CMake package config: a project outside the tree finds it with
# find_package(vdbmesh), links vdbmesh::vdbmesh, builds and runs.
set -euo pipefail
VDBMESH=$1
SRC=$2
BUILD=$(cd "$(dirname "$VDBMESH")/.." && pwd)
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
cmake --install "$BUILD" --prefix "$T/prefix" >"$T/install.log" 2>&1 || { cat "$T/install.log"; exit 1; }
cmake -S "$SRC/tests/e2e/consumer" -B "$T/build" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$T/prefix" >"$T/configure.log" 2>&1 || { cat "$T/configure.log"; exit 1; }
cmake --build "$T/build" >"$T/build.log" 2>&1 || { tail -30 "$T/build.log"; exit 1; }
LD_LIBRARY_PATH="$T/prefix/lib:$T/prefix/lib/x86_64-linux-gnu:${LD_LIBRARY_PATH:-}" "$T/build/consumer"
