#!/usr/bin/env bash
# scripts/build_validation_surveys.sh, small (--num_images 10, three of its
# twelve surveys): each survey has the kind its seed is listed with, the
# corpus it writes lists them for bench_validation.sh, a re-run makes nothing
# again, a survey of another kind than listed is refused, bad arguments exit 2.
source "$(dirname "$0")/test_lib.sh"
build=$SOURCE_DIR/scripts/build_validation_surveys.sh
work=$WORK_DIR/validation_surveys
rm -rf "$work"
mkdir -p "$work"
log=$work.log
three=sim_follow_300003,sim_mixed_tilted_310007,rendered_held_320005

expect_exit 0 "$log" "$build" --only "$three" --num_images 10 "$work" "$DEEPAAT_BIN"
check "the first run simulated" contains "$log" "simulate sim_follow_300003 (seed 300003)"
check "and rendered" contains "$log" "render_block: .*rendered_held_320005"
surveys=$work/surveys
check "the follow survey turns the camera with the drone, nadir" json_true \
  "$surveys/sim_follow_300003/simulation.json" \
  '.seed == 300003 and .num_images == 10 and (.flight | (.fixed_camera_heading or .mixed_camera_heading | not) and .oblique_angle_deg == 0)'
check "the mixed tilted survey draws the heading strip by strip and tilts the camera" json_true \
  "$surveys/sim_mixed_tilted_310007/simulation.json" \
  '.seed == 310007 and (.flight | .mixed_camera_heading and .oblique_angle_deg > 0)'
rendered=$surveys/rendered_held_320005
check "the rendered survey holds the heading, at 1200 px at most" json_true "$rendered/simulation.json" \
  '.seed == 320005 and .flight.fixed_camera_heading and ([.camera.width, .camera.height] | max) <= 1200'
check "it was photographed and labelled" test -f "$rendered/labels.txt" -a \
  "$(ls "$rendered/images" | grep -c 'JPG$')" -eq 10
manifest=$work/blocks/manifest.tsv
for name in sim_follow_300003 sim_mixed_tilted_310007 rendered_held_320005; do
  check "$name is a validation block of the corpus" \
    awk -F'\t' -v n="$name" '$1 == n && $2 == "val" && $8 == "ok" { found = 1 } END { exit !found }' "$manifest"
done
check "and only those" test "$(tail -n +2 "$manifest" | wc -l)" -eq 3

expect_exit 0 "$log" "$build" --only "$three" --num_images 10 "$work" "$DEEPAAT_BIN"
check "a re-run simulates nothing again" not_contains "$log" "simulate sim_"
check "nor renders" not_contains "$log" "render_block:"

# A finished survey whose drawn kind is not the listed one (as after a change
# of the randomiser) stops the script, naming it.
json=$surveys/sim_follow_300003/simulation.json
jq '.flight.mixed_camera_heading = true' "$json" > "$json.tmp" && mv "$json.tmp" "$json"
expect_exit 1 "$log" "$build" --only sim_follow_300003 --num_images 10 "$work" "$DEEPAAT_BIN"
check "a survey of another kind is refused" contains "$log" \
  "sim_follow_300003: seed 300003 drew a mixed survey, not follow"

expect_exit 2 "$log" "$build" --only sim_nowhere "$work" "$DEEPAAT_BIN"
check "an unknown survey name is a usage error naming it" contains "$log" "no survey 'sim_nowhere'"
expect_exit 2 "$log" "$build" --num_images 0 "$work" "$DEEPAAT_BIN"
check "so is --num_images 0" contains "$log" "positive integer"
finish
