# Held-out simulated surveys of the network benchmarks (seeds no training
# block uses). Sourced by bench_network.sh and bench_network_ablation.sh.
#   heldout_survey DEEPAAT DIR SEED [SIMULATE_FLAG...]  -> simulates DIR once (250 images)
heldout_survey() {
  local deepaat=$1 dir=$2 seed=$3
  shift 3
  if [ ! -f "$dir/database.db" ]; then
    rm -rf "$dir"
    "$deepaat" simulate --output_path "$dir" --num_images 250 --seed "$seed" --write_plot 0 \
      --Features.num_keypoints 1500 --Flight.heading_deg $((seed % 180)) "$@" > "$dir.log" 2>&1
  fi
}

# The gimbal-held, tilted, wide-angle survey (as testerarm flies).
HELDOUT_FIXED_HEADING_FLAGS=(--Flight.fixed_camera_heading 1 --Flight.oblique_angle_deg 12
  --Camera.width 1600 --Camera.height 1200 --Camera.focal_length_px 1000)
