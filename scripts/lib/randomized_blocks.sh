# Domain-randomised blocks (`deepaat simulate --Sim.randomize 1`,
# mapper/sim/domain_randomization.h), each made once: a block that is already
# there is kept. Sourced after workflow.sh by train_randomized.sh and
# build_validation_surveys.sh.
#   simulate_randomized DEEPAAT DIR SEED [SIMULATE_FLAG...]
#   render_randomized DEEPAAT DIR SEED NUM_IMAGES [SIMULATE_FLAG...]
#   randomized_kind DIR   -> follow|held|mixed, + "_tilted" for a camera tilt

simulate_randomized() {
  local deepaat=$1 dir=$2 seed=$3
  shift 3
  [ -f "$dir/database.db" ] && return 0
  rm -rf "$dir"
  run_stage "simulate $(basename "$dir") (seed $seed)" "$dir.log" nice -n 19 "$deepaat" simulate \
    --output_path "$dir" --seed "$seed" --Sim.randomize 1 --write_plot 0 --num_threads 2 "$@"
  grep -a '^simulate: randomised' "$dir.log" | sed 's/^/  /'
}

# Photographed at <= 1200 px, real COLMAP SIFT and spatial matching with the
# corpus' recipe (2,048 features, 30 neighbours within 300 m), labels from the
# rendered depth (scripts/render_block.sh).
render_randomized() {
  local deepaat=$1 dir=$2 seed=$3 num_images=$4
  shift 4
  [ -f "$dir/labels.txt" ] && return 0
  rm -rf "$dir"
  mkdir -p "$(dirname "$dir")"
  DEEPAAT_BIN=$deepaat nice -n 19 "$WORKFLOW_ROOT/scripts/render_block.sh" --seed "$seed" \
    --num_images "$num_images" --max_num_features 2048 --max_num_neighbors 30 \
    --max_distance 300 "$dir" --Sim.randomize 1 --Sim.max_image_size 1200 "$@" > "$dir.log" 2>&1 ||
    die "rendering $(basename "$dir") (seed $seed) failed; see $dir.log"
  grep -a '^simulate: randomised\|^render_block:' "$dir.log" | sed 's/^/  /'
}

# The heading mode and tilt the randomiser drew for the block in DIR.
randomized_kind() {
  jq -r '.flight | (if .mixed_camera_heading then "mixed" elif .fixed_camera_heading
    then "held" else "follow" end) + (if .oblique_angle_deg > 0 then "_tilted" else "" end)' \
    "$1/simulation.json"
}
