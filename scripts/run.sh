#!/usr/bin/env bash
# The main job: set up a fresh Debian 12 machine, build (Release), train an object-coordinate forest for each real
# dataset from its meshes and the real background frames (or reuse build/<dataset>.forest), and run the CRF pipeline
# of Michel et al. 2017 and the RANSAC baseline on the real frames: LM-O frame 3 (8 objects) and the two YCB-Video
# frames of ycbv-val (7 objects); then the LM-O forest on the YCB-Video frames, where none of its objects is. Tables
# on stdout; BOP CSV, JSON report and overlays in results/<run>/.
# Usage: scripts/run.sh [SHARED_DATA_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
data="${1:-$(cd .. && pwd)/shared/data}"
for d in pose/lmo pose/ycbv-val backgrounds; do
  if [ ! -e "$data/$d" ]; then
    echo "run: no $d in $data" >&2
    exit 1
  fi
done
scripts/setup.sh

cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build/release -j "$(nproc)" --target pose_app
app=build/release/pose_app/pose_app

for dataset in lmo ycbv-val; do
  forest=build/$dataset.forest
  if [ -f "$forest" ]; then
    echo "Reusing $forest (delete it to train again)"
  else
    echo "Training the $dataset forest: its models rendered into real background frames (no test data)"
    "$app" train --dataset "$data/pose/$dataset" --backgrounds "$data/backgrounds" --out "$forest.part"
    mv "$forest.part" "$forest"
  fi
done

for dataset in lmo ycbv-val; do
  echo
  echo "== $dataset: the forest's quality on the real frames"
  "$app" predict --dataset "$data/pose/$dataset" --forest "build/$dataset.forest"
  echo
  echo "== $dataset: both estimators on the real frames"
  out=results/$dataset-real
  "$app" eval --dataset "$data/pose/$dataset" --predictor forest --forest "build/$dataset.forest" --method both \
    --overlay-every 1 --out "$out"
  echo "Overlays (ground truth blue, estimate green, pose-consistent pixels red): $out/overlays/"
done

echo
echo "== The LM-O objects on the YCB-Video frames (none of them is there)"
"$app" absent --dataset "$data/pose/lmo" --predictor forest --forest build/lmo.forest --method both \
  --frames "$data/pose/ycbv-val" --out results/lmo-absent-on-ycbv
