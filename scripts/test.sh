#!/usr/bin/env bash
# Installs the dependencies, builds surfrec (Release) and runs the whole test suite with ctest.
#   scripts/test.sh            # build dir: build/
#   BUILD_DIR=out scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}

scripts/install-deps.sh --blender   # Blender for the add-on's test (tests/blender/)
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build "$BUILD_DIR" --parallel "$(nproc 2>/dev/null || echo 2)"
ctest --test-dir "$BUILD_DIR" --output-on-failure --timeout 1800 --parallel "$(nproc 2>/dev/null || echo 2)"
