#!/usr/bin/env bash
# README command 1: install, build, then mesh the bundled sample (samples/lblock.vdb, a level set
# vdb_tool made from samples/lblock.obj) into a hex mesh and print its quality.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
mkdir -p out
build/cmd/vdbmesh -read samples/lblock.vdb -hex -smooth -quality convention=verdict \
  -write out/lblock.vtu out/lblock.msh out/lblock.inp
echo "wrote out/lblock.vtu out/lblock.msh out/lblock.inp"
