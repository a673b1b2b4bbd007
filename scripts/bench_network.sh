#!/usr/bin/env bash
# Network benchmark (docs/benchmarks.md, "Network"): the shipped weights on
# held-out simulated clusters of 100-130 images and on the real sets in
# ../shared/data (references = their COLMAP models, similarity-aligned to the
# GPS), plus the forward time of a synthetic 130-image / 300k-observation
# cluster.
#   scripts/bench_network.sh [BUILD_DIR] [WORK_DIR]
set -euo pipefail
source "$(dirname "$0")/lib/heldout_surveys.sh"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="${1:-$ROOT/build}"
WORK="${2:-/tmp/deepaat_bench_network}"
DATA="$ROOT/../shared/data"
WEIGHTS="${WEIGHTS:-$ROOT/network/weights/deepaat_default.weights}"
export OMP_WAIT_POLICY=PASSIVE
BENCH="$BUILD/network/deepaat_bench_network"
DEEPAAT="$BUILD/mapper/cli/deepaat"
mkdir -p "$WORK"

echo "== speed (synthetic 130-image clusters)"
for nnz in 100000 300000; do
  "$BENCH" --weights "$WEIGHTS" --num_threads 2 --speed_observations "$nnz"
done

echo "== held-out simulated surveys (seeds never used in training)"
for seed in 3001 3002; do
  dir="$WORK/heldout_$seed"
  heldout_survey "$DEEPAAT" "$dir" "$seed"
  "$BENCH" --weights "$WEIGHTS" --block "$dir" --num_clusters 4 --min_images 100 --max_images 130
done
echo "-- seed 3004: gimbal-held heading, 12 deg tilt, 1600x1200 wide-angle frames"
heldout_survey "$DEEPAAT" "$WORK/heldout_3004" 3004 "${HELDOUT_FIXED_HEADING_FLAGS[@]}"
"$BENCH" --weights "$WEIGHTS" --block "$WORK/heldout_3004" --num_clusters 4 --min_images 100 --max_images 130

echo "== real data sets"
for set in brighton_beach odm_test_data testerarm; do
  if [ -f "$DATA/$set/database.db" ]; then
    "$BENCH" --weights "$WEIGHTS" --block "$DATA/$set" --num_clusters 2 --min_images 100 --max_images 130
  else
    echo "skipped $set: $DATA/$set not found"
  fi
done

echo "== generalisation across cluster sizes (trained on 100-130 images)"
"$BENCH" --weights "$WEIGHTS" --block "$WORK/heldout_3001" --num_clusters 4 --min_images 30 --max_images 50
dir="$WORK/heldout_3003_large"
if [ ! -f "$dir/database.db" ]; then
  rm -rf "$dir"
  "$DEEPAAT" simulate --output_path "$dir" --num_images 450 --seed 3003 --write_plot 0 \
    --Features.num_keypoints 1000 --Flight.heading_deg 70 > "$dir.log" 2>&1
fi
"$BENCH" --weights "$WEIGHTS" --block "$dir" --num_clusters 2 --min_images 400 --max_images 430
