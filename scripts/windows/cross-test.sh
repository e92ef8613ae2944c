#!/usr/bin/env bash
# Windows check on Linux: cross-builds the core library, the CLI and their tests with MinGW-w64,
# runs ctest under Wine, then reconstructs the 20 damsmall BGEO frames with the Windows surfrec.exe
# (under Wine) and the Linux build and checks that both give the same meshes.
#
#   scripts/windows/cross-test.sh
#
# Environment: BUILD_DIR (default build-windows), LINUX_BUILD_DIR (default build),
# SURFREC_SHARED_DATA (default ../shared/data beside the checkout), WINEPREFIX (default
# /tmp/surfrec-wineprefix, created on first use), CI (with CI=true missing shared data is an error,
# otherwise the mesh comparison is skipped with a message).
# VTK, OpenMesh, the viewer and the benchmarks are switched off: Debian has no MinGW builds of them
# (../shared/notes/windows-mingw-wine.md).
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD
BUILD_DIR=${BUILD_DIR:-build-windows}
LINUX_BUILD_DIR=${LINUX_BUILD_DIR:-build}
START=$(date +%s)
step() { echo "== cross-test [$(( $(date +%s) - START )) s] $*"; }

# 1. Packages: the default build/test list plus the MinGW-w64 compiler, MinGW zlib and Wine.
step "packages"
scripts/install-deps.sh --windows

# 2. Header-only dependencies: copies of the Debian headers and CMake configs in an overlay prefix
#    inside the build dir (never -I/usr/include, which would bring glibc headers into the build).
#    Rebuilt only when the Debian packages change, so a rerun does not touch the headers' times.
OVERLAY=$ROOT/$BUILD_DIR/hdr-prefix
stamp=$(dpkg-query -W -f='${Package} ${Version}\n' libcli11-dev nlohmann-json3-dev doctest-dev)
if [[ ! -f $OVERLAY/.stamp || $(cat "$OVERLAY/.stamp") != "$stamp" ]]; then
  step "header overlay in $OVERLAY"
  rm -rf "$OVERLAY"
  mkdir -p "$OVERLAY/include" "$OVERLAY/share/cmake" "$OVERLAY/lib/cmake"
  cp -a /usr/include/CLI /usr/include/nlohmann /usr/include/doctest "$OVERLAY/include/"
  cp -a /usr/share/cmake/CLI11 /usr/share/cmake/nlohmann_json "$OVERLAY/share/cmake/"
  cp -a /usr/lib/cmake/doctest "$OVERLAY/lib/cmake/"
  # doctest's exported targets hard-code the /usr prefix; make them relative to the copy.
  sed -i 's|set(_IMPORT_PREFIX "/usr")|get_filename_component(_IMPORT_PREFIX "${CMAKE_CURRENT_LIST_DIR}/../../.." ABSOLUTE)|' \
    "$OVERLAY/lib/cmake/doctest/doctestTargets.cmake"
  echo "$stamp" > "$OVERLAY/.stamp"
fi

# 3. Wine: a private prefix and a persistent wineserver, started detached from our pipes before
#    anything runs an .exe (otherwise Wine's services inherit ctest's output pipe and ctest waits).
export WINEPREFIX=${WINEPREFIX:-/tmp/surfrec-wineprefix} WINEDEBUG=-all WINEARCH=win64
step "wine prefix $WINEPREFIX"
mkdir -p "$WINEPREFIX"
wineserver -p </dev/null >/dev/null 2>&1
trap 'wineserver -k >/dev/null 2>&1 || true' EXIT
wine wineboot -i </dev/null >/dev/null 2>&1

# 4. Configure, build, test.
step "configure $BUILD_DIR"
generator=()
if [[ ! -f $BUILD_DIR/CMakeCache.txt ]] && command -v ninja >/dev/null; then generator=(-G Ninja); fi
cmake -S . -B "$BUILD_DIR" "${generator[@]}" \
  -DCMAKE_TOOLCHAIN_FILE="$ROOT/scripts/windows/mingw-w64-x86_64.cmake" -DSURFREC_MINGW_OVERLAY="$OVERLAY" \
  -DCMAKE_BUILD_TYPE=Release \
  -DSURFREC_WITH_VTK=OFF -DSURFREC_WITH_OPENMESH=OFF -DSURFREC_WITH_VIEWER=OFF -DSURFREC_BUILD_BENCHMARKS=OFF \
  -DSURFREC_WITH_OPENVDB=OFF
step "build"
cmake --build "$BUILD_DIR" --parallel "$(nproc 2>/dev/null || echo 2)"
if objdump -p "$BUILD_DIR/cli/surfrec.exe" | grep -i 'DLL Name' | grep -viE 'KERNEL32|msvcrt|ADVAPI32|USER32|SHELL32|WS2_32|api-ms-win' ; then
  echo "cross-test: surfrec.exe imports non-system DLLs (static linking failed)" >&2; exit 1
fi
step "ctest under wine"
ctest_log=$BUILD_DIR/ctest-wine.log
set +e
ctest --test-dir "$BUILD_DIR" --output-on-failure --timeout 600 2>&1 | tee "$ctest_log"
ctest_rc=${PIPESTATUS[0]}
set -e
echo "Windows (MinGW-w64, Wine) ctest summary: $(grep -E 'tests passed|tests failed' "$ctest_log" | tail -1)"
if ((ctest_rc != 0)); then echo "cross-test: ctest under wine failed (rc $ctest_rc)" >&2; exit 1; fi

# 5. The Windows CLI and the Linux CLI must reconstruct the damsmall frames to the same meshes.
DATA=${SURFREC_SHARED_DATA:-$ROOT/../shared/data}
FRAMES=$DATA/sph/damsmall/bgeo
if [[ ! -d $FRAMES ]]; then
  if [[ ${CI:-} == true ]]; then echo "cross-test: shared data $FRAMES missing, and CI=true requires it" >&2; exit 1; fi
  echo "SKIPPED mesh comparison: shared data $FRAMES not found (set SURFREC_SHARED_DATA)"
  step "done (comparison skipped)"
  exit 0
fi
LINUX_EXE=$LINUX_BUILD_DIR/cli/surfrec
if [[ ! -f $LINUX_BUILD_DIR/CMakeCache.txt ]]; then
  step "configure Linux build $LINUX_BUILD_DIR"
  cmake -S . -B "$LINUX_BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release
fi
# Always asked for, so the comparison never uses a stale Linux binary; a no-op when it is current.
step "Linux surfrec in $LINUX_BUILD_DIR"
cmake --build "$LINUX_BUILD_DIR" --target surfrec --parallel "$(nproc 2>/dev/null || echo 2)"

OUT_WIN=$BUILD_DIR/damsmall-windows OUT_LIN=$BUILD_DIR/damsmall-linux
rm -rf "$OUT_WIN" "$OUT_LIN"; mkdir -p "$OUT_WIN" "$OUT_LIN"
shopt -s nullglob
frames=("$FRAMES"/*.bgeo)
if ((${#frames[@]} == 0)); then echo "cross-test: no .bgeo frames in $FRAMES" >&2; exit 1; fi
step "reconstructing ${#frames[@]} damsmall frames (Windows under wine, then Linux)"
for f in "${frames[@]}"; do
  name=$(basename "$f" .bgeo).ply
  wine "$BUILD_DIR/cli/surfrec.exe" frame configs/damsmall.json --input "$f" --output "$OUT_WIN/$name" --threads 2 --quiet
done
step "Linux frames"
for f in "${frames[@]}"; do
  name=$(basename "$f" .bgeo).ply
  "$LINUX_EXE" frame configs/damsmall.json --input "$f" --output "$OUT_LIN/$name" --threads 2 --quiet
done
step "comparing meshes"
python3 scripts/windows/compare_ply.py "$OUT_WIN" "$OUT_LIN" --tol 1e-6
step "done: Windows build tested under wine, meshes identical"
