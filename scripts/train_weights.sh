#!/usr/bin/env bash
# Reproducible recipe of the shipped weights network/weights/deepaat_default.weights:
# simulates the training and validation blocks, then runs `deepaat train`.
#   scripts/train_weights.sh [WORK_DIR] [DEEPAAT_BINARY]
# WORK_DIR (default /tmp/deepaat_train) receives the blocks, the log and the
# checkpoint; the last step is copied to network/weights/deepaat_default.weights.
# Took 75 min on the 2-core machine (26 blocks ~30 s, 10,000 steps at
# 0.27-0.9 s/step; docs/network.md).
set -euo pipefail
# OpenMP threads must not spin-wait: on a busy 2-core machine spinning made
# steps 3-5x slower.
export OMP_WAIT_POLICY=PASSIVE
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
WORK="${1:-/tmp/deepaat_train}"
DEEPAAT="${2:-$ROOT/build/mapper/cli/deepaat}"
NUM_STEPS="${NUM_STEPS:-10000}"
mkdir -p "$WORK/blocks"

# name seed images altitude fwd side hills buildings focal k gps_h gps_v outliers oblique crossing heading fixed_heading width height
# train15-22 and val04: gimbal-held headings (return strips look backwards, as in
# brighton_beach and testerarm) and wide-angle small frames (testerarm: 800x600, 80 deg).
BLOCKS="
train01 1001 220 100 0.80 0.70 20 1.5 3400 -0.02  1.5 3.0 0.15  0 0   0  0 4000 3000
train02 1002 240  70 0.75 0.65 10 3.0 3000 -0.03  2.5 5.0 0.20  0 0  30  0 4000 3000
train03 1003 200 150 0.85 0.75 40 0.5 3600 -0.01  1.0 2.0 0.10  0 0  90  0 4000 3000
train04 1004 260  90 0.70 0.60 30 2.0 3200  0.01  4.0 8.0 0.25  0 0 -45  0 4000 3000
train05 1005 220 120 0.80 0.70  5 4.0 3400 -0.02  3.0 6.0 0.15 15 0  10  0 4000 3000
train06 1006 200  60 0.85 0.70 15 1.0 3000 -0.04  2.0 4.0 0.12  0 0 135  0 4000 3000
train07 1007 240 110 0.75 0.75 50 0.2 3500 -0.02  1.5 3.0 0.18  0 1   0  0 4000 3000
train08 1008 200  80 0.80 0.65 25 2.5 3300  0.00  5.0 9.0 0.22 25 0  60  0 4000 3000
train09 1009 260 130 0.70 0.70 10 1.5 3600 -0.03  2.0 3.0 0.15  0 0 -90  0 4000 3000
train10 1010 220 100 0.85 0.60 35 3.0 3100 -0.01  3.5 7.0 0.20  0 0 170  0 4000 3000
train11 1011 200  75 0.78 0.72 20 0.8 3400 -0.02  1.0 2.0 0.08 10 0 -20  0 4000 3000
train12 1012 240 140 0.82 0.68 45 1.2 3250 -0.02  2.5 5.0 0.17  0 0  45  0 4000 3000
train13 1013 220  95 0.72 0.62 12 2.2 3550 -0.03  4.5 6.0 0.24 20 0 -120  0 4000 3000
train14 1014 200 115 0.80 0.74 28 1.8 3050  0.01  1.8 4.0 0.13  0 1  75  0 4000 3000
train15 1015 220 100 0.80 0.70 15 1.5 3400 -0.02  2.0 4.0 0.15  0 0   0  1 4000 3000
train16 1016 240  80 0.78 0.68 25 2.0 2600 -0.03  3.0 6.0 0.18 12 1  45  1 4000 3000
train17 1017 200 120 0.82 0.72 10 1.0  950  0.00  1.5 3.0 0.12 15 0 -30  1 1600 1200
train18 1018 220  90 0.75 0.65 35 3.0 3200 -0.01  4.0 7.0 0.22  0 0 120  1 4000 3000
train19 1019 260 110 0.80 0.75  5 2.5  900 -0.02  2.5 5.0 0.20  0 0 -75  0 1600 1200
train20 1020 200  70 0.85 0.70 20 1.2 3000 -0.03  1.2 2.5 0.10 20 0 160  1 4000 3000
train21 1021 240 130 0.72 0.66 40 0.6 2500 -0.02  3.5 6.0 0.16  8 1 -10  1 4000 3000
train22 1022 220 100 0.80 0.70 18 2.0 1000  0.01  2.0 4.0 0.14 10 1  80  1 1600 1200
val01    2001 200 100 0.80 0.70 22 1.6 3400 -0.02  2.0 4.0 0.15  0 0  20  0 4000 3000
val02    2002 200  85 0.76 0.66 30 2.5 3200 -0.02  3.0 6.0 0.20 15 0 -60  0 4000 3000
val03    2003 200 125 0.83 0.72 15 1.0 3500 -0.01  1.5 3.0 0.12  0 0 100  0 4000 3000
val04    2004 200  95 0.80 0.70 20 1.8 1000 -0.02  2.0 4.0 0.15 12 0 -40  1 1600 1200
"
TRAIN=()
VAL=()
while read -r name seed n alt fwd side hills bld focal k gh gv out obl cross heading fixed w h; do
  [ -z "$name" ] && continue
  dir="$WORK/blocks/$name"
  if [ ! -f "$dir/database.db" ]; then
    rm -rf "$dir"
    "$DEEPAAT" simulate --output_path "$dir" --num_images "$n" --seed "$seed" --write_plot 0 \
      --Features.num_keypoints 1500 --Flight.altitude_agl_m "$alt" \
      --Flight.forward_overlap "$fwd" --Flight.side_overlap "$side" \
      --Terrain.hill_height_m "$hills" --Terrain.building_density_per_ha "$bld" \
      --Camera.focal_length_px "$focal" --Camera.radial_k "$k" \
      --Gps.bias_horizontal_m "$gh" --Gps.bias_vertical_m "$gv" \
      --Gps.noise_horizontal_m "$(echo "$gh * 0.6" | bc -l)" \
      --Gps.noise_vertical_m "$(echo "$gv * 0.6" | bc -l)" \
      --Matching.outlier_ratio "$out" --Flight.oblique_angle_deg "$obl" \
      --Flight.crossing_grid "$cross" --Flight.heading_deg "$heading" \
      --Flight.fixed_camera_heading "$fixed" --Camera.width "$w" --Camera.height "$h" > "$dir.log" 2>&1
  fi
  case "$name" in train*) TRAIN+=("$dir") ;; val*) VAL+=("$dir") ;; esac
done <<< "$BLOCKS"

# One real block with a COLMAP reference, for real SIFT descriptors and DJI
# intrinsics: brighton_beach (BSD-2-Clause, the only shared set whose licence
# lets derived files ship). odm_test_data and testerarm stay held out.
REAL_BLOCK="${REAL_BLOCK:-$ROOT/../shared/data/brighton_beach}"
if [ -f "$REAL_BLOCK/database.db" ] && [ -d "$REAL_BLOCK/reference" ]; then
  TRAIN+=("$REAL_BLOCK")
else
  echo "train_weights.sh: no real block at $REAL_BLOCK; training on simulated blocks only" >&2
fi

"$DEEPAAT" train --train "${TRAIN[@]}" --val "${VAL[@]}" \
  --output_path "$WORK/best_on_validation.pt" --checkpoint "$WORK/checkpoint.pt" \
  --num_steps "$NUM_STEPS" --lr 1e-3 --lr_decay 0.9 --lr_decay_steps 800 \
  --min_images 100 --max_images 130 --max_tracks_per_sample 6000 \
  --width 64 --depth 3 --pe_levels 4 --val_every 100 --num_val_samples 6 \
  --num_threads 2 --seed 1 ${RESUME:+--resume}
# Ship the last step: the 6 validation clusters' loss is too noisy to pick
# a step by (docs/network.md, "The shipped weights").
cp "$WORK/checkpoint.pt" "$ROOT/network/weights/deepaat_default.weights"
