#!/usr/bin/env bash
# Installs every Debian 12 package surfrec needs to build, test and document itself.
# Idempotent: packages already present are skipped; `apt-get update` runs only when needed.
#
#   scripts/install-deps.sh            build + test dependencies
#   scripts/install-deps.sh --bench    also what the peer benchmarks need (TBB, GNU time)
#   scripts/install-deps.sh --windows  also the MinGW-w64 cross compiler, MinGW zlib and Wine (scripts/windows/cross-test.sh)
#   scripts/install-deps.sh --reliability  also clang with libFuzzer and the sanitizer runtimes
#   scripts/install-deps.sh --blender  also Blender (the add-on's tests, docs/blender.md)
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git python3 python3-numpy
  python3-dev pybind11-dev python3-pytest python3-meshio
  zlib1g-dev nlohmann-json3-dev libcli11-dev doctest-dev libbenchmark-dev
  libvtk9-dev libopenmesh-dev libopenvdb-dev python3-openvdb
  libglfw3-dev libimgui-dev libstb-dev libglm-dev libgl-dev python3-glad
  xvfb xauth libgl1-mesa-dri xdotool
  doxygen
)
for arg in "$@"; do
  case "$arg" in
    --bench)   packages+=(libtbb-dev time) ;;
    --windows) packages+=(g++-mingw-w64-x86-64-posix libz-mingw-w64-dev wine wine64) ;;
    --reliability) packages+=(clang llvm libclang-rt-14-dev libomp-14-dev) ;;
    --blender) packages+=(blender) ;;
    *) echo "install-deps: unknown option $arg" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
echo "install-deps: installing ${missing[*]}"
if ! $SUDO apt-get install -y --no-install-recommends "${missing[@]}"; then
  $SUDO apt-get update
  $SUDO apt-get install -y --no-install-recommends "${missing[@]}"
fi
