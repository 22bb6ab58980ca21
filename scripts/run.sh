#!/usr/bin/env bash
# The main job: set up a fresh Debian 12 machine, build (Release), train the object-coordinate forest on synthetic
# scenes of the LM-O models (or reuse build/lmo.forest), and run the CRF pipeline of Michel et al. 2017 and the
# RANSAC baseline on the real LM-O frame 3 for all 8 objects: the table on stdout, BOP CSV, JSON report and
# overlays in results/lmo-frame3/.
# Usage: scripts/run.sh [SHARED_DATA_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
data="${1:-$(cd .. && pwd)/shared/data}"
lmo="$data/pose/lmo"
if [ ! -f "$lmo/camera.json" ]; then
  echo "run: no LM-O dataset at $lmo" >&2
  exit 1
fi
scripts/setup.sh

cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build/release -j "$(nproc)" --target pose_app
app=build/release/pose_app/pose_app

forest=build/lmo.forest
if [ -f "$forest" ]; then
  echo "Reusing $forest (delete it to train again)"
else
  echo "Training the forest on the LM-O models rendered into real background frames (no test data)"
  "$app" train --dataset "$lmo" --backgrounds "$data/backgrounds" --out "$forest.part"
  mv "$forest.part" "$forest"
fi
echo "Forest quality on the real frame:"
"$app" predict --dataset "$lmo" --forest "$forest"
echo
out=results/lmo-frame3
"$app" eval --dataset "$lmo" --predictor forest --forest "$forest" --method both --overlay-every 1 --out "$out"
echo "Overlays (ground truth blue, estimate green, pose-consistent pixels red): $out/overlays/"
