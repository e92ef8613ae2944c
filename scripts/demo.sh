#!/usr/bin/env bash
# The main job on a fresh clone: install dependencies, build surfrec, generate an example splash
# scene and reconstruct its surface. Prints the metrics and where the mesh is.
#   scripts/demo.sh               # example/ holds the particles and the mesh afterwards
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}

scripts/install-deps.sh
if [ ! -f "$BUILD_DIR/build.ninja" ]; then
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$BUILD_DIR" --target surfrec --parallel "$(nproc 2>/dev/null || echo 2)"

"$BUILD_DIR/cli/surfrec" generate --output-dir example --frames 1
echo
"$BUILD_DIR/cli/surfrec" frame configs/example.json --folder example --frame 1
