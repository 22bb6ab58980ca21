#!/usr/bin/env bash
# How much one real-frame result owes to the forest's training seed: trains the forest of a dataset once per seed
# (with the given `pose_app train` options), then predicts and runs both estimators on the dataset's real frames, and
# prints a line per seed: the forest's precision, recall and inliers within 5 mm, and per method the objects right
# and those whose pool holds a right pose. Judge a training setting by its line spread, not by one forest.
# Usage: scripts/seed_spread.sh DATASET_DIR BACKGROUNDS_DIR OUT_DIR SEEDS [train options...]
#   e.g. scripts/seed_spread.sh ../shared/data/pose/lmo ../shared/data/backgrounds /tmp/spread "1 2 3" --trees 5
# Needs a Release build (build/release, as scripts/run.sh makes it). Each training takes about 10 minutes on 2 cores.
set -euo pipefail
if [ $# -lt 4 ]; then
  sed -n 2,8p "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
fi
dataset=$1 backgrounds=$2 out=$3 seeds=$4
shift 4
app="$(cd "$(dirname "$0")/.." && pwd)/build/release/pose_app/pose_app"
if [ ! -x "$app" ]; then
  echo "seed_spread: no $app; build it first (scripts/run.sh does)" >&2
  exit 1
fi
mkdir -p "$out"
for seed in $seeds; do
  dir=$out/seed_$seed
  mkdir -p "$dir"
  if [ ! -f "$dir/forest" ]; then
    echo "seed $seed: training (log in $dir/train.log)" >&2
    "$app" train --dataset "$dataset" --backgrounds "$backgrounds" --seed "$seed" --out "$dir/forest.part" "$@" \
      > "$dir/train.log" 2>&1
    mv "$dir/forest.part" "$dir/forest"
  fi
  "$app" predict --dataset "$dataset" --forest "$dir/forest" > "$dir/predict.log" 2>&1
  "$app" eval --dataset "$dataset" --predictor forest --forest "$dir/forest" --method both --overlay-every 0 \
    --out "$dir/eval" > "$dir/eval.log" 2>&1
done
# shellcheck disable=SC2086  # the seeds are a list, one argument each
python3 - "$out" $seeds <<'EOF'
import json, sys
out, seeds = sys.argv[1], sys.argv[2:]
print(f"{'seed':>6} | precision |   recall | < 5 mm | < 5 mm, sym. | CRF right (pool) | RANSAC right (pool)")
for seed in seeds:
    d = f"{out}/seed_{seed}"
    lines = open(f"{d}/predict.log").read().splitlines()
    header = [c.strip() for c in next(l for l in lines if l.startswith("Object")).split("|")]
    cells = [c.strip() for c in next(l for l in lines if l.startswith("All")).split("|")]
    precision, recall, within5, within5_sym = (cells[header.index(name)] for name in
                                               ("precision", "recall", "inliers < 5 mm", "< 5 mm, sym."))
    methods = json.load(open(f"{d}/eval/report.json"))["methods"]
    def counts(m):
        e = methods[m]["estimates"]
        return f"{sum(x['correct'] for x in e)} ({sum(x['pool_correct'] for x in e)}) of {len(e)}"
    print(f"{seed:>6} | {precision:>9} | {recall:>8} | {within5:>6} | {within5_sym:>12} | {counts('crf'):>16} | "
          f"{counts('ransac'):>19}")
EOF
