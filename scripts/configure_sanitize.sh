#!/usr/bin/env bash
# Configures build/sanitize, the clang++ C++20 build under AddressSanitizer + UndefinedBehaviorSanitizer that
# scripts/test.sh tests and scripts/fuzz.sh fuzzes: -O1 with Eigen force-inlined (GMOPT_INLINE_EIGEN), line tables
# for the stack traces, the libFuzzer targets; no benchmarks, no Python module, and no examples (the docs' programs
# run as tests in the Release build; what they call, the unit tests call here).
# Usage: scripts/configure_sanitize.sh   (from anywhere)
set -euo pipefail
cd "$(dirname "$0")/.."
san="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
cmake -S . -B build/sanitize -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Debug \
  -DCMAKE_CXX_STANDARD=20 -DCMAKE_CXX_FLAGS="-O1 $san" -DCMAKE_CXX_FLAGS_DEBUG=-gline-tables-only -DCMAKE_EXE_LINKER_FLAGS="$san" \
  -DGMOPT_WERROR=ON -DGMOPT_INLINE_EIGEN=ON -DGMOPT_BUILD_BENCH=OFF -DGMOPT_BUILD_EXAMPLES=OFF -DGMOPT_BUILD_FUZZERS=ON -DGMOPT_BUILD_PYTHON=OFF >/dev/null
