#!/usr/bin/env bash
# scripts/reconstruct.sh end to end on the bundled 12-image rendered sample (small
# SIFT settings to stay fast), checked with colmap model_analyzer. Leaves the
# workspace for the batch and benchmark tests (fixture sample_workspace).
source "$(dirname "$0")/test_lib.sh"
reconstruct=$SOURCE_DIR/scripts/reconstruct.sh
small=(--max_image_size 400 --max_num_features 512 --max_num_neighbors 8 --num_threads 2)
rm -rf "$SAMPLE_WORKSPACE" "$WORK_DIR/reconstruct_ba"
mkdir -p "$WORK_DIR"
images_before=$(cd "$SAMPLE_IMAGES" && sha256sum -- *)

expect_exit 0 "$WORK_DIR/reconstruct.log" "$reconstruct" "${small[@]}" "$SAMPLE_IMAGES" "$SAMPLE_WORKSPACE"
cat "$WORK_DIR/reconstruct.log"
model=$SAMPLE_WORKSPACE/sparse/0
[ -d "$model" ] || { fail "no model; see $SAMPLE_WORKSPACE/logs"; finish; }
check "workspace has database.db" test -s "$SAMPLE_WORKSPACE/database.db"
for file in cameras.bin images.bin points3D.bin origin.txt; do
  check "model has $file" test -s "$model/$file"
done
check "the images are unchanged" test "$(cd "$SAMPLE_IMAGES" && sha256sum -- *)" = "$images_before"

# model_analyzer's figures: (nearly) all images, a real point cloud, sane errors.
read -r registered points observations track_length reprojection < <(model_stats "$model") ||
  fail "colmap model_analyzer cannot read $model"
echo "model: registered $registered/12, points $points, observations $observations," \
     "track length $track_length, reprojection $reprojection px"
check "all 12 images registered" test "${registered:-0}" -eq 12
check "at least 300 points" test "${points:-0}" -ge 300
check "mean track length > 2" less_equal 2.0001 "${track_length:-0}"
check "mean reprojection error < 1 px" less_equal "${reprojection:-99}" 1.0
check "the summary reports the same figures" contains "$WORK_DIR/reconstruct.log" \
  "$registered/12 images registered, $points points"

# The georeferencing side file: the ENU origin lies inside the survey.
read -r lat lon _ < "$model/origin.txt"
check "origin latitude near the sample's GPS" less_equal "$(awk -v a="$lat" 'BEGIN { print (a - 47.3769) ^ 2 }')" 0.0001
check "origin longitude near the sample's GPS" less_equal "$(awk -v a="$lon" 'BEGIN { print (a - 8.5417) ^ 2 }')" 0.0001

# Against the exact truth of the rendered sample: a gross-error check. With SIFT on 400 px
# images (GSD ~0.3 m), 12 nadir photos and a focal prior 2.5 % short, three runs measured
# centre errors of 0.32-0.72 m mean and rotations of 0.38-1.24 deg max (the runs differ:
# colmap's threads order the features); precision is benchmarked (scripts/bench_render.sh).
"$DEEPAAT_BIN" evaluate --model_path "$model" --reference_path "$SAMPLE_DIR/reference" --align 1 --json \
  > "$WORK_DIR/evaluate.json" || fail "deepaat evaluate against the sample's truth"
position_mean=$(jq '.position_error_m.mean' "$WORK_DIR/evaluate.json")
rotation_max=$(jq '.rotation_error_deg.max' "$WORK_DIR/evaluate.json")
echo "against the truth: centre error mean $position_mean m, rotation error max $rotation_max deg"
check "centres within 1.5 m of the truth on average after a similarity" less_equal "${position_mean:-99}" 1.5
check "rotations within 2.5 deg of the truth" less_equal "${rotation_max:-99}" 2.5

# An existing model is never overwritten.
expect_exit 1 "$WORK_DIR/rerun.log" "$reconstruct" "${small[@]}" "$SAMPLE_IMAGES" "$SAMPLE_WORKSPACE"
check "rerun names the existing model" contains "$WORK_DIR/rerun.log" "sparse/0 already exists"

# Reusing a database and the optional colmap bundle_adjuster stage: the
# refined model keeps its images and the side file, and BA does not make it worse.
mkdir -p "$WORK_DIR/reconstruct_ba"
cp "$SAMPLE_WORKSPACE/database.db" "$WORK_DIR/reconstruct_ba/"
expect_exit 0 "$WORK_DIR/reconstruct_ba.log" "$reconstruct" "${small[@]}" --bundle_adjust \
  "$SAMPLE_IMAGES" "$WORK_DIR/reconstruct_ba"
check "database reuse is announced" contains "$WORK_DIR/reconstruct_ba.log" "reusing"
check "bundle_adjuster ran" contains "$WORK_DIR/reconstruct_ba.log" "colmap bundle_adjuster"
check "refined model keeps origin.txt" test -s "$WORK_DIR/reconstruct_ba/sparse/0/origin.txt"
check "no staging folder left" test -z "$(ls -A "$WORK_DIR/reconstruct_ba/sparse" | grep -v '^0$')"
read -r ba_registered _ _ _ ba_reprojection < <(model_stats "$WORK_DIR/reconstruct_ba/sparse/0") ||
  fail "colmap model_analyzer cannot read the refined model"
echo "refined: registered $ba_registered, reprojection $ba_reprojection px"
check "refined model keeps the images" test "${ba_registered:-0}" -eq "${registered:-1}"
check "bundle_adjuster does not make it worse" less_equal "${ba_reprojection:-99}" "$(awk -v a="${reprojection:-0}" 'BEGIN { print a + 0.05 }')"
finish
