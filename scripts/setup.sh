#!/usr/bin/env bash
# Installs what a fresh Debian 12 machine needs to build, test and run gmopt and pose_app.
# Idempotent: prints nothing and touches nothing when every package is already there.
set -euo pipefail

packages=(
  cmake ninja-build g++ clang libclang-rt-14-dev pkg-config   # toolchains (clang for sanitizers and libFuzzer)
  libgtest-dev libgmock-dev libbenchmark-dev                  # tests and benchmarks
  libmaxflow-dev                                              # the max-flow gco uses, for bench_expansion_peer
  libeigen3-dev nlohmann-json3-dev libcli11-dev               # geometry, JSON, command lines
  zlib1g-dev libpng-dev                                       # gzip model files, PNG images
  time                                                        # peak-memory figures in the benchmark scripts
  python3-dev pybind11-dev python3-pybind11 python3-numpy     # the Python module
  python3-pytest python3-setuptools python3-pip python3-venv  # its tests and pip install
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

if [ "$(id -u)" -ne 0 ]; then
  echo "setup: missing packages: ${missing[*]}; run this script as root (or install them with apt-get)" >&2
  exit 1
fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
