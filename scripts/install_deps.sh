#!/usr/bin/env bash
# Installs the Debian 12 packages dyntraj needs to build, test and run its demo, plus any extra
# package names given as arguments (e.g. `scripts/install_deps.sh clang`). Idempotent: when every
# package is already installed it changes nothing and needs neither root nor the network.
set -euo pipefail

packages=(
  build-essential cmake ninja-build            # toolchain
  libeigen3-dev libnlopt-cxx-dev               # the library's dependencies
  nlohmann-json3-dev                           # the dyntraj tool only
  libgtest-dev googletest libbenchmark-dev     # tests and benchmarks
  python3 python3-matplotlib python3-numpy     # demo summary and race plots
  python3-dev pybind11-dev python3-pytest      # the Python package (python/) and its tests
  python3-distributed                          # its Dask cluster test (dyntraj.sweep executor)
  python3-setuptools python3-wheel python3-pip # pip install --no-build-isolation .
  valgrind                                     # memcheck of the unit tests (.ci/run)
  "$@"
)

if ! command -v dpkg-query >/dev/null 2>&1; then
  echo "install_deps: not a Debian system; install these yourself: ${packages[*]}" >&2
  exit 0
fi

missing=()
for package in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}\n' "$package" 2>/dev/null | grep -q '^install ok installed$'; then
    missing+=("$package")
  fi
done
if ((${#missing[@]} == 0)); then
  echo "install_deps: all ${#packages[@]} packages are installed"
  exit 0
fi

if [[ $(id -u) -eq 0 ]]; then
  as_root=()
elif command -v sudo >/dev/null 2>&1; then
  as_root=(sudo)
else
  echo "install_deps: missing ${missing[*]}; run as root or install sudo" >&2
  exit 1
fi
echo "install_deps: installing ${missing[*]}"
"${as_root[@]}" apt-get update
"${as_root[@]}" env DEBIAN_FRONTEND=noninteractive \
  apt-get install -y --no-install-recommends "${missing[@]}"
