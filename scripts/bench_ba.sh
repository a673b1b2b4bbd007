#!/usr/bin/env bash
# Bundle adjustment benchmark: `deepaat bundle_adjuster` against
# `colmap bundle_adjuster` on the same models, same machine.
#  1. the COLMAP reference models of the real data sets (BA from COLMAP's
#     own optimum: the time to re-adjust, and whether the error stays);
#  2. a simulated survey (`deepaat simulate`, default 1,000 images): the
#     ground truth with every pose perturbed (ROT_DEG, TRANS_M) and every
#     point moved (POINT_M), adjusted, then compared with the truth.
# Usage: scripts/bench_ba.sh [BUILD_DIR] [WORK_DIR]
# Env: NUM_IMAGES (1000), SEED (1), ROT_DEG (2), TRANS_M (2), POINT_M (1),
#      DATASETS ("odm_test_data testerarm"), COLMAP (1: also time colmap).
set -euo pipefail

ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="${1:-$ROOT/build}"
WORK="${2:-$(mktemp -d /tmp/deepaat_bench_ba.XXXXXX)}"
NUM_IMAGES="${NUM_IMAGES:-1000}"
SEED="${SEED:-1}"
ROT_DEG="${ROT_DEG:-2}"
TRANS_M="${TRANS_M:-2}"
POINT_M="${POINT_M:-1}"
DATASETS="${DATASETS:-odm_test_data testerarm}"
COLMAP="${COLMAP:-1}"
DEEPAAT="$BUILD/mapper/cli/deepaat"
PERTURB="$BUILD/tests/sfm/perturb_model"
DATA="$ROOT/../shared/data"

cmake --build "$BUILD" --target deepaat perturb_model -j2 > /dev/null
mkdir -p "$WORK"
echo "bench_ba: work folder $WORK; $(nproc) cores; load $(cut -d' ' -f1-3 /proc/loadavg)"

# time_run NAME CMD...: wall / user+sys seconds and peak memory to NAME.time
time_run() {
  local name="$1"
  shift
  /usr/bin/time -f "%e %U %S %M" -o "$WORK/$name.time" "$@" > "$WORK/$name.log" 2>&1
  read -r wall user sys kb < "$WORK/$name.time"
  printf '%-34s wall %7.2f s  cpu %7.2f s  peak %6.0f MB\n' "$name" "$wall" \
    "$(echo "$user + $sys" | bc)" "$(echo "$kb / 1024" | bc)"
}

evaluate() {  # MODEL REFERENCE: one line of the figures that matter
  "$DEEPAAT" evaluate --model_path "$1" --reference_path "$2" --json |
    tr -d '\n ' |
    sed -E 's/.*"mean_reprojection_error_px":([0-9.e+-]+).*"position_error_m":\{"max":([0-9.e+-]+),"mean":([0-9.e+-]+).*"rotation_error_deg":\{"max":([0-9.e+-]+),"mean":([0-9.e+-]+).*/  mean reproj \1 px; position error mean \3 max \2 m; rotation error mean \5 max \4 deg/'
  echo
}

ba_pair() {  # NAME INPUT REFERENCE [deepaat flags...]
  local name="$1" input="$2" reference="$3"
  shift 3
  mkdir -p "$WORK/$name.deepaat" "$WORK/$name.colmap"
  time_run "$name: deepaat bundle_adjuster" \
    "$DEEPAAT" bundle_adjuster --input_path "$input" --output_path "$WORK/$name.deepaat" "$@"
  grep -E "^BA:" "$WORK/$name: deepaat bundle_adjuster.log" | sed 's/^/  /'
  evaluate "$WORK/$name.deepaat" "$reference"
  if [ "$COLMAP" = 1 ]; then
    time_run "$name: colmap bundle_adjuster" \
      colmap bundle_adjuster --input_path "$input" --output_path "$WORK/$name.colmap"
    evaluate "$WORK/$name.colmap" "$reference"
  fi
}

# 1. Real data: re-adjust COLMAP's reference models.
for dataset in $DATASETS; do
  ref="$DATA/$dataset/reference"
  [ -d "$ref" ] || { echo "skip $dataset (no $ref)"; continue; }
  echo "$dataset: COLMAP reference $(colmap model_analyzer --path "$ref" 2>&1 |
    grep -oE 'Mean reprojection error: [0-9.]+px')"
  ba_pair "$dataset" "$ref" "$ref"
  COLMAP=0 ba_pair "$dataset filter" "$ref" "$ref" --BundleAdjustment.filter 1
done

# 2. Simulated survey.
SIM="$WORK/sim$NUM_IMAGES"
if [ ! -d "$SIM/reference" ]; then
  time_run "simulate $NUM_IMAGES images" \
    "$DEEPAAT" simulate --output_path "$SIM" --num_images "$NUM_IMAGES" --seed "$SEED" \
    --write_plot 0
fi
"$PERTURB" "$SIM/reference" "$WORK/sim_perturbed" "$ROT_DEG" "$TRANS_M" "$POINT_M" "$SEED" |
  sed 's/^/  /'
colmap model_analyzer --path "$SIM/reference" 2>&1 | grep -E "Images|Points|Observations|reprojection" |
  sed 's/^/  truth: /'
ba_pair "sim$NUM_IMAGES" "$WORK/sim_perturbed" "$SIM/reference"
COLMAP=0 ba_pair "sim$NUM_IMAGES all points" "$WORK/sim_perturbed" "$SIM/reference" \
  --BundleAdjustment.max_points_per_image 0 --BundleAdjustment.max_observations_per_point 0
