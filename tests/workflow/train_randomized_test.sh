#!/usr/bin/env bash
# scripts/train_randomized.sh end to end, tiny: two domain-randomised blocks
# of 30 images (their drawn options in simulation.json), a few steps of the
# 6-D rotation head on clusters of 20-30 images, a resumed run, fine-tuning
# from the shipped weights (--init_weights), and the weights it wrote run by
# `deepaat predict` (the native pass' 6-D hook).
source "$(dirname "$0")/test_lib.sh"
work=$WORK_DIR/train_randomized
rm -rf "$work"
mkdir -p "$WORK_DIR"
log=$work.log
export NUM_BLOCKS=1 NUM_VAL=1 MIN_BLOCK_IMAGES=30 MAX_BLOCK_IMAGES=30 MIN_IMAGES=20 MAX_IMAGES=30
export MAX_TRACKS=1500 VAL_EVERY=2
expect_exit 0 "$log" env NUM_STEPS=2 "$SOURCE_DIR/scripts/train_randomized.sh" "$work" "$DEEPAAT_BIN"
check "a randomised block was simulated" test -f "$work/blocks/train1/database.db"
check "its drawn options are recorded" json_true "$work/blocks/train1/simulation.json" '.num_images == 30 and .seed == 100001'
check "the validation block has another seed" json_true "$work/blocks/val1/simulation.json" '.seed == 200001'
check "the 6-D head was trained" contains "$work/train.log" "rotation_output=6d"
check "a validation line" contains "$work/train.log" "] val step 2 "
check "the weights say 6d" contains "$work/best_on_validation.weights" '"rotation_output":"6d"'
expect_exit 0 "$log" env NUM_STEPS=4 "$SOURCE_DIR/scripts/train_randomized.sh" --resume "$work" "$DEEPAAT_BIN"
check "the run resumed at step 2" contains "$log" "resumed from .* at step 2"
check "and went on to step 4" contains "$log" "] step 4/4 "
check "the blocks were not simulated again" not_contains "$log" "simulate train1"
# Fine-tuning the shipped (quaternion) weights: every tensor taken, the start
# scored on validation; a 6-D head on them takes all but its last layer.
shipped=$SOURCE_DIR/network/weights/deepaat_default.weights
tune=$WORK_DIR/train_randomized_tune
rm -rf "$tune" && mkdir -p "$tune" && ln -s "$work/blocks" "$tune/blocks"
expect_exit 0 "$log" env NUM_STEPS=2 ROTATION_OUTPUT=quaternion INIT_WEIGHTS="$shipped" \
  "$SOURCE_DIR/scripts/train_randomized.sh" "$tune" "$DEEPAAT_BIN"
check "the quaternion run took every tensor of the shipped weights" contains "$log" \
  "] init_weights .*: took \([0-9]*\) of \1 tensors, none left at initialisation$"
check "and scored its start" contains "$log" "] val step 0 "
rm -rf "$tune/checkpoint.weights"*
expect_exit 0 "$log" env NUM_STEPS=2 INIT_WEIGHTS="$shipped" \
  "$SOURCE_DIR/scripts/train_randomized.sh" "$tune" "$DEEPAAT_BIN"
check "the 6-D run left only the head's last layer" contains "$log" \
  "] init_weights .*: took [0-9]* of [0-9]* tensors; left at initialisation: rot2.weight (file \[4, 64\], model \[6, 64\]), rot2.bias (file \[4\], model \[6\])$"
echo "not a weights file" > "$tune/bad.weights"
expect_exit 1 "$log" "$DEEPAAT_BIN" train --train "$work/blocks/train1" --output_path "$tune/x.weights" \
  --num_steps 1 --init_weights "$tune/bad.weights"
check "a bad --init_weights file is a one-line error naming it" \
  test "$(grep -c . "$log")" -eq 1 -a "$(grep -c "bad.weights" "$log")" -eq 1
mkdir -p "$work/predict"
expect_exit 0 "$log" "$DEEPAAT_BIN" predict --database_path "$work/blocks/val1/database.db" \
  --output_path "$work/predict" --DeepAAT.weights_path "$work/checkpoint.weights"
check "deepaat predict ran the 6-D weights" test -f "$work/predict/0/images.bin"
# Tilted and rendered training blocks (NUM_TILTED, NUM_RENDERED): each made
# once, the rendered one by scripts/render_block.sh (real SIFT, capped image size)
# and listed RENDERED_REPEAT times.
more=$WORK_DIR/train_randomized_more
rm -rf "$more" && mkdir -p "$more" && ln -s "$work/blocks" "$more/blocks"
expect_exit 0 "$log" env NUM_STEPS=1 NUM_TILTED=1 NUM_RENDERED=1 RENDERED_IMAGES=10 RENDERED_REPEAT=2 \
  "$SOURCE_DIR/scripts/train_randomized.sh" "$more" "$DEEPAAT_BIN"
check "a tilted block of seed 110001" json_true "$work/blocks/tilted1/simulation.json" \
  '.seed == 110001 and .flight.oblique_angle_deg > 0'
rendered=$more/rendered/rendered1
check "a rendered block of seed 120001 and 10 images" json_true "$rendered/simulation.json" \
  '.seed == 120001 and .num_images == 10'
check "photographed at 1200 px at most" json_true "$rendered/simulation.json" \
  '([.camera.width, .camera.height] | max) <= 1200'
check "its photos and labels from the rendered depth" test -f "$rendered/labels.txt" -a \
  "$(ls "$rendered/images" | grep -c 'JPG$')" -eq 10
check "trained on 1 + 1 tilted + 2 x 1 rendered blocks" contains "$log" "^training on 4 blocks, validating on 1$"
rendered_inliers=$(sed -n 's|.*] train block .*/rendered1: .*, \([0-9.]*\)% inlier observations.*|\1|p' "$log" | head -1)
check "the rendered block is labelled from its labels.txt (${rendered_inliers:-no}% inliers)" \
  awk -v p="${rendered_inliers:-0}" 'BEGIN { exit !(p > 50) }'
expect_exit 0 "$log" env NUM_STEPS=1 NUM_TILTED=1 NUM_RENDERED=1 RENDERED_IMAGES=10 \
  "$SOURCE_DIR/scripts/train_randomized.sh" "$more" "$DEEPAAT_BIN"
check "a second run renders nothing again" not_contains "$log" "simulate --Render.images"
# --Sim.oblique_probability: every randomised block tilted at 1, none at 0,
# a probability past 1 refused.
for p in 0 1; do
  expect_exit 0 "$log" "$DEEPAAT_BIN" simulate --output_path "$work/oblique$p" --seed 100001 \
    --Sim.randomize 1 --num_images 20 --Sim.oblique_probability $p --write_plot 0
done
check "oblique probability 1 tilts the camera" json_true "$work/oblique1/simulation.json" '.flight.oblique_angle_deg > 0'
check "oblique probability 0 does not" json_true "$work/oblique0/simulation.json" '.flight.oblique_angle_deg == 0'
if "$DEEPAAT_BIN" simulate --output_path "$work/oblique2" --Sim.randomize 1 \
    --Sim.oblique_probability 2 > "$log" 2>&1; then
  fail "a probability past 1 was accepted"
fi
check "a probability past 1 is refused, naming the flag" contains "$log" "oblique_probability.*not in range"
check "and nothing was simulated" test ! -e "$work/oblique2/database.db"
finish
