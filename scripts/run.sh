#!/usr/bin/env bash
# The main job: set up a fresh Debian 12 machine, build gmopt (Release) and solve every real MRF instance in
# ../shared/data/mrf with each of gmopt's solvers, printing one table per solver.
# Usage: scripts/run.sh [SHARED_DATA_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
data="${1:-$(cd .. && pwd)/shared/data}"
scripts/setup.sh

cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build/release -j "$(nproc)" --target gmopt-solve

mapfile -t models < <(find "$data/mrf" -path "$data/mrf/originals" -prune -o -type f \
  \( -name '*.uai' -o -name '*.uai.gz' -o -name '*.LG' -o -name '*.LG.gz' \) -print | sort)
if [ ${#models[@]} -eq 0 ]; then
  echo "run: no model files under $data/mrf" >&2
  exit 1
fi
echo "Solving ${#models[@]} instances from $data/mrf (reference E: energy of the instance's .MAP labelling)"
for solver in icm trws qpbo; do
  echo
  build/release/tools/gmopt-solve --table --solver "$solver" "${models[@]}"
done
