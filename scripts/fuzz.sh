#!/usr/bin/env bash
# Fuzzes every reader with libFuzzer under ASan + UBSan: gmopt's UAI / LG / evidence / MAP reader and pose_app's
# PLY, depth and colour PNG, BOP JSON, results CSV, forest and prediction readers.
#   scripts/fuzz.sh [SECONDS]        each target for SECONDS (default 60)
#   FUZZ_RUNS=1000000 scripts/fuzz.sh   each target for that many executions instead
# Builds in build/sanitize (scripts/configure_sanitize.sh, as scripts/test.sh does), keeps each target's corpus in
# build/sanitize/fuzz-corpus/<target> between runs, and prints executions, coverage and crashes per target. A crash
# leaves its input as build/sanitize/fuzz-corpus/crash-<target>-*: add it to the target's regression folder
# (tests/data/broken_uai or pose_app/fuzz/regressions/<reader>) once fixed.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
scripts/configure_sanitize.sh
readers="ply depth_png rgb_png results_csv forest prediction bop_json"
targets="fuzz_uai pose_fuzz_seeds"
for r in $readers; do targets="$targets fuzz_$r"; done
# shellcheck disable=SC2086
cmake --build build/sanitize -j "$(nproc)" --target $targets
out=build/sanitize/fuzz-corpus
mkdir -p "$out"
build/sanitize/pose_app/fuzz/pose_fuzz_seeds "$out/seeds"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
limit="-max_total_time=$seconds"
[[ -n "${FUZZ_RUNS:-}" ]] && limit="-runs=$FUZZ_RUNS"
printf '%-18s %12s %8s %8s %s\n' target executions cov ft result
status=0
run() {  # name binary seed-folders...
  local name=$1 bin=$2
  shift 2
  mkdir -p "$out/$name"
  local log="$out/$name.log" result=ok
  if ! "$bin" "$limit" -rss_limit_mb=2048 -max_len=8192 -print_final_stats=1 -artifact_prefix="$out/crash-$name-" \
      "$out/$name" "$@" >"$log" 2>&1; then
    result="FAILED (see $log)"
    status=1
  fi
  local execs cov ft
  execs=$(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | awk '{print $2}' | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | awk '{print $2}')
  ft=$(grep -o 'ft: [0-9]*' "$log" | tail -1 | awk '{print $2}')
  printf '%-18s %12s %8s %8s %s\n' "$name" "${execs:-?}" "${cov:-?}" "${ft:-?}" "$result"
}
run uai build/sanitize/tests/fuzz/fuzz_uai tests/data/fuzz_seeds tests/data/broken_uai
for r in $readers; do
  extra=()
  [[ -d pose_app/fuzz/regressions/$r ]] && extra+=("pose_app/fuzz/regressions/$r")
  run "$r" "build/sanitize/pose_app/fuzz/fuzz_$r" "$out/seeds/$r" "${extra[@]}"
done
exit $status
