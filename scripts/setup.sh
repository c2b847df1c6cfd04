#!/usr/bin/env bash
# Set-up on a fresh Debian machine: installs the Debian packages chutelab needs (only those
# missing, so a re-run is fast and changes nothing), then configures and builds.
#
#   scripts/setup.sh              Release build into build/
#   scripts/setup.sh --sanitize   AddressSanitizer + UBSan build into build-asan/
#
# Environment: BUILD_DIR overrides the build folder, CMAKE_ARGS adds cmake options.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

sanitize=0
for arg in "$@"; do
  case "$arg" in
    --sanitize) sanitize=1 ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) echo "setup.sh: error: unknown option '$arg'" >&2; exit 1 ;;
  esac
done

packages=(
  cmake ninja-build g++ pkg-config git clang-format
  libopencv-dev libeigen3-dev libceres-dev libfftw3-dev libhdf5-dev hdf5-tools zlib1g-dev
  libtiff-dev libpng-dev libjpeg-dev libdeflate-dev
  libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev libtomlplusplus-dev nlohmann-json3-dev
  python3-matplotlib chromium
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  echo "setup.sh: installing ${missing[*]}"
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

if ((sanitize)); then
  build_dir=${BUILD_DIR:-build-asan}
  # Benchmarks under a sanitizer measure nothing useful; debug info makes reports readable.
  cmake_flags=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DCHUTELAB_SANITIZE=ON -DCHUTELAB_BUILD_BENCHMARKS=OFF)
else
  build_dir=${BUILD_DIR:-build}
  cmake_flags=(-DCMAKE_BUILD_TYPE=Release)
fi
# shellcheck disable=SC2086
cmake -S . -B "$build_dir" -G Ninja "${cmake_flags[@]}" ${CMAKE_ARGS:-}
cmake --build "$build_dir" -j "$(nproc)"
