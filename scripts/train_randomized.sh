#!/usr/bin/env bash
# Trains the network on domain-randomised simulated blocks (issue 20,
# mapper/sim/domain_randomization.h) plus the real training blocks of a
# corpus, validating on held-out randomised blocks; resumable.
#   scripts/train_randomized.sh [--corpus CORPUS_DIR] [--resume] WORK_DIR [DEEPAAT_BINARY]
# Environment (defaults): NUM_BLOCKS (40) training blocks of seeds 100001..,
# NUM_VAL (4; 0 = none) validation blocks of seeds 200001.., MIN_BLOCK_IMAGES (80) /
# MAX_BLOCK_IMAGES (300) per block,
# NUM_STEPS (10000), ROTATION_OUTPUT (6d), WIDTH (64), MIN_IMAGES (30) /
# MAX_IMAGES (400) per training cluster, MAX_TRACKS (6000) per cluster,
# LR (1e-3), LR_DECAY_STEPS (800), VAL_EVERY (100), NUM_THREADS (2), INIT_WEIGHTS (none: a
# weights file to fine-tune, `deepaat train --init_weights`), TURN (1: each
# training cluster's world turned by a random heading, `--turn_about_vertical`),
# CAMERA_MOMENTS (0; 1: `--camera_moments 1`), NUM_TILTED (0) more training blocks of
# seeds 110001.. that fly a camera tilt 9 times in 10 (`--Sim.oblique_probability 0.9`),
# NUM_RENDERED (0) rendered training blocks of seeds 120001.. (scripts/render_block.sh:
# randomised surveys photographed at <= 1200 px, real COLMAP SIFT and spatial matching with
# the corpus' recipe, labels from the rendered depth) of RENDERED_IMAGES (80) images each,
# in RENDERED_DIR (WORK_DIR/rendered; runs may share it), each listed RENDERED_REPEAT (1) times.
# CORPUS_DIR/manifest.tsv (scripts/build_training_corpus.sh): its blocks of
# role train and status ok are added, each REAL_REPEAT (1) times (a block
# listed k times is drawn k times as often); blocks of role val are never used.
# Writes WORK_DIR/blocks/, WORK_DIR/train.log, WORK_DIR/best_on_validation.weights
# and the checkpoint WORK_DIR/checkpoint.weights; never the shipped weights.
set -euo pipefail
source "$(dirname "$0")/lib/workflow.sh"
source "$(dirname "$0")/lib/randomized_blocks.sh"
USAGE="usage: scripts/train_randomized.sh [--corpus CORPUS_DIR] [--resume] WORK_DIR [DEEPAAT_BINARY]"
corpus="" resume=""
while [ $# -gt 0 ]; do
  case $1 in
    -h|--help) sed -n '2,25p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --corpus) [ $# -ge 2 ] || usage_error "--corpus needs a value"; corpus=$2; shift 2 ;;
    --resume) resume=--resume; shift ;;
    -*) usage_error "unknown option $1" ;;
    *) break ;;
  esac
done
[ $# -ge 1 ] && [ $# -le 2 ] || usage_error "WORK_DIR is required"
work=$1
deepaat=${2:-$(find_deepaat)}
[ -x "$deepaat" ] || die "$deepaat is not an executable"
[ -z "$corpus" ] || [ -f "$corpus/manifest.tsv" ] || die "$corpus/manifest.tsv does not exist"
# OpenMP threads must not spin-wait on a shared machine (docs/network.md).
export OMP_WAIT_POLICY=PASSIVE
mkdir -p "$work/blocks"

rendered_dir=${RENDERED_DIR:-$work/rendered}
simulate() {  # simulate NAME SEED [FLAGS...]: a randomised block of WORK_DIR/blocks
  local name=$1 seed=$2
  shift 2
  simulate_randomized "$deepaat" "$work/blocks/$name" "$seed" \
    --Sim.min_images "${MIN_BLOCK_IMAGES:-80}" --Sim.max_images "${MAX_BLOCK_IMAGES:-300}" "$@"
}

train=() val=()
for ((i = 1; i <= ${NUM_BLOCKS:-40}; i++)); do
  simulate "train$i" $((100000 + i)); train+=("$work/blocks/train$i")
done
for ((i = 1; i <= ${NUM_TILTED:-0}; i++)); do
  simulate "tilted$i" $((110000 + i)) --Sim.oblique_probability 0.9; train+=("$work/blocks/tilted$i")
done
for ((i = 1; i <= ${NUM_RENDERED:-0}; i++)); do
  render_randomized "$deepaat" "$rendered_dir/rendered$i" $((120000 + i)) "${RENDERED_IMAGES:-80}"
  for ((k = 0; k < ${RENDERED_REPEAT:-1}; k++)); do train+=("$rendered_dir/rendered$i"); done
done
for ((i = 1; i <= ${NUM_VAL:-4}; i++)); do
  simulate "val$i" $((200000 + i)); val+=("$work/blocks/val$i")
done
if [ -n "$corpus" ]; then
  while IFS=$'\t' read -r name role _ _ _ _ _ status; do
    [ "$role" = train ] && [ "$status" = ok ] || continue
    for ((k = 0; k < ${REAL_REPEAT:-1}; k++)); do train+=("$corpus/$name"); done
  done < <(tail -n +2 "$corpus/manifest.tsv")
fi
echo "training on ${#train[@]} blocks, validating on ${#val[@]}"

val_flags=() init_flags=()
[ ${#val[@]} -eq 0 ] || val_flags=(--val "${val[@]}")
[ -z "${INIT_WEIGHTS:-}" ] || init_flags=(--init_weights "$INIT_WEIGHTS")
nice -n 19 "$deepaat" train --train "${train[@]}" "${val_flags[@]}" "${init_flags[@]}" \
  --output_path "$work/best_on_validation.weights" --checkpoint "$work/checkpoint.weights" \
  --num_steps "${NUM_STEPS:-10000}" --lr "${LR:-1e-3}" --lr_decay 0.9 \
  --lr_decay_steps "${LR_DECAY_STEPS:-800}" \
  --min_images "${MIN_IMAGES:-30}" --max_images "${MAX_IMAGES:-400}" \
  --max_tracks_per_sample "${MAX_TRACKS:-6000}" --rotation_output "${ROTATION_OUTPUT:-6d}" \
  --turn_about_vertical "${TURN:-1}" --camera_moments "${CAMERA_MOMENTS:-0}" --width "${WIDTH:-64}" --depth 3 --pe_levels 4 --val_every "${VAL_EVERY:-100}" \
  --num_val_samples 8 --num_threads "${NUM_THREADS:-2}" --seed 1 $resume 2>&1 | tee -a "$work/train.log"
