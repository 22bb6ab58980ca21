#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine, then builds and runs every test twice:
#   1. Release build with g++ (C++17, warnings as errors): unit, oracle, real-data, packaging and example tests;
#      then the Python module built as a user builds it, `pip install --no-build-isolation .` into a fresh venv
#      (offline, Debian's python3, warnings as errors), and its tests (pytest) on the installed module.
#   2. clang++ build in C++20 under AddressSanitizer + UndefinedBehaviorSanitizer, plus a bounded libFuzzer run.
# Usage: scripts/test.sh            (from anywhere; run as root on a fresh machine so setup can install packages)
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh

jobs=$(nproc)
echo "== Release build (g++, C++17, -Werror)"
python=/usr/bin/python3  # Debian's, whose numpy, pytest and pybind11 setup.sh installs
# No benchmarks here (a minute of compiling, no test): a build configured with the defaults builds them.
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release -DGMOPT_WERROR=ON -DGMOPT_BUILD_PYTHON=OFF \
  -DGMOPT_BUILD_BENCH=OFF >/dev/null
cmake --build build/release -j "$jobs"
ctest --test-dir build/release -j "$jobs" --output-on-failure

echo "== pip install --no-build-isolation . into a fresh venv (offline), Python tests on the installed module"
rm -rf build/venv
"$python" -m venv --system-site-packages build/venv
CFLAGS="-Wall -Wextra -Wpedantic -Werror" build/venv/bin/pip install --quiet --no-build-isolation --no-index . 2>&1 |
  grep -v "^$" || true
build/venv/bin/python -c "import gmopt, sys; sys.exit(0 if 'build/venv' in gmopt.__file__ else 1)"
(cd build && GMOPT_SHARED_DATA_DIR="$PWD/../../shared/data" GMOPT_SOLVE="$PWD/release/tools/gmopt-solve" \
  venv/bin/python -m pytest -q -p no:cacheprovider ../tests/python)

echo "== Sanitizer build (clang++, C++20, ASan + UBSan) and fuzzing"
scripts/configure_sanitize.sh
cmake --build build/sanitize -j "$jobs"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir build/sanitize -j "$jobs" --output-on-failure
