#!/usr/bin/env bash
# Installs the surfrec Python module for the user's python3 (Debian's /usr/bin/python3), from
# Debian's packages only: installs the build dependencies, builds the module and copies the
# package into the user's site-packages (python3 -m site --user-site).
#   scripts/install-python.sh               # build dir: build/
#   BUILD_DIR=out scripts/install-python.sh
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
PYTHON=${PYTHON:-/usr/bin/python3}

scripts/install-deps.sh
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DPython_EXECUTABLE="$PYTHON"
cmake --build "$BUILD_DIR" --target surfrec_python --parallel "$(nproc 2>/dev/null || echo 2)"

target=$("$PYTHON" -m site --user-site)
mkdir -p "$target"
rm -rf "$target/surfrec"
cp -r "$BUILD_DIR/python/surfrec" "$target/surfrec"
# Outside the source tree, so the installed package (not the build's) is what imports.
(cd / && "$PYTHON" -c "import surfrec, sys; print('surfrec', surfrec.__version__, 'installed in', surfrec.__path__[0])")
