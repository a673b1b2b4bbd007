#!/usr/bin/env bash
# The paper's ablation on simulated data (docs/benchmarks.md, "Network
# ablation"): the same short training budget for each variant -- encoding
# order L = 2 / 4 / 6, without the GPS input, without the descriptor input,
# without the outlier head (BCE weight 0) -- then each model scored on the
# held-out simulated surveys of scripts/bench_network.sh (seeds 3001, 3002).
#   scripts/bench_network_ablation.sh [BUILD_DIR] [WORK_DIR]
# Needs the training blocks of scripts/train_weights.sh in
# ${TRAIN_WORK:-/tmp/deepaat_train}/blocks (run that script first).
# NUM_STEPS (default 1200) steps per variant, ~5 min each on 2 cores.
set -euo pipefail
source "$(dirname "$0")/lib/heldout_surveys.sh"
export OMP_WAIT_POLICY=PASSIVE
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="${1:-$ROOT/build}"
WORK="${2:-/tmp/deepaat_ablation}"
BLOCKS="${TRAIN_WORK:-/tmp/deepaat_train}/blocks"
NUM_STEPS="${NUM_STEPS:-1200}"
DEEPAAT="$BUILD/mapper/cli/deepaat"
BENCH="$BUILD/network/deepaat_bench_network"
mkdir -p "$WORK"
[ -d "$BLOCKS/train01" ] || { echo "error: no training blocks in $BLOCKS (run scripts/train_weights.sh)" >&2; exit 1; }

TRAIN=("$BLOCKS"/train??)
VAL=("$BLOCKS"/val??)
HELDOUT=()
for seed in 3001 3002; do
  dir="$WORK/heldout_$seed"
  heldout_survey "$DEEPAAT" "$dir" "$seed"
  HELDOUT+=("$dir")
done

# name | extra flags of deepaat train
VARIANTS="
full|--pe_levels 4
L2|--pe_levels 2
L6|--pe_levels 6
no_gps|--pe_levels 4 --use_gps 0
no_descriptors|--pe_levels 4 --use_descriptors 0
no_outlier_head|--pe_levels 4 --outlier_weight 0
"
table="$WORK/ablation.md"
echo "| variant | F1 (all-inlier) | rotation (deg) | position (m) | GPS (m) | train time (s) |" > "$table"
echo "|---|---|---|---|---|---|" >> "$table"
while IFS='|' read -r name flags; do
  [ -z "$name" ] && continue
  weights="$WORK/$name.pt"
  start=$(date +%s)
  if [ ! -f "$weights" ]; then
    # shellcheck disable=SC2086
    "$DEEPAAT" train --train "${TRAIN[@]}" --val "${VAL[@]}" --output_path "$weights" \
      --checkpoint "$WORK/$name.ckpt" --num_steps "$NUM_STEPS" --lr 1e-3 --lr_decay 0.9 \
      --lr_decay_steps 300 --min_images 100 --max_images 130 --max_tracks_per_sample 6000 \
      --width 64 --depth 3 --val_every 200 --num_val_samples 6 --num_threads 2 --seed 1 \
      $flags > "$WORK/$name.train.log" 2>&1
  fi
  seconds=$(( $(date +%s) - start ))
  "$BENCH" --weights "$weights" --block "${HELDOUT[@]}" --num_clusters 4 --min_images 100 \
    --max_images 130 > "$WORK/$name.eval.log" 2>&1
  # Mean of the held-out blocks' "total" lines (4 clusters each).
  row=$(grep "^  total " "$WORK/$name.eval.log" | awk '
    { for (i = 1; i <= NF; ++i) {
        if ($i == "F1" && $(i - 1) != "(all-inlier") f1 += $(i + 1)
        if ($i == "(all-inlier") base += $(i + 2)
        if ($i == "rot") rot += $(i + 1)
        if ($i == "pos") pos += $(i + 1)
        if ($i == "gps") gps += $(i + 1) }
      ++n }
    END { printf "%.4f (%.4f) | %.2f | %.2f | %.2f", f1 / n, base / n, rot / n, pos / n, gps / n }')
  echo "| $name | $row | $seconds |" >> "$table"
  echo "$name: $row"
done <<< "$VARIANTS"
cat "$table"
