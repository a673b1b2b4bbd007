#!/usr/bin/env bash
# The shipped network on a rendered block (real SIFT by COLMAP, labels by
# `deepaat label`) vs a pure-simulation block of the same survey (same seed,
# camera, flight; simulated keypoints, descriptors and matches): `deepaat
# predict` (network poses + triangulated inliers, no BA) then `deepaat
# evaluate --labels --align 1` against the truth. Table in WORK/bench.md.
set -euo pipefail
source "$(dirname "$0")/lib/workflow.sh"
USAGE="usage: scripts/bench_network_rendered.sh [--rendered_block DIR] WORK

--rendered_block DIR   reuse a scripts/render_block.sh block (default: render one, 100 images, seed 1)"
rendered=""
case ${1:-} in -h|--help) echo "$USAGE"; exit 0 ;; esac
if [ "${1:-}" = "--rendered_block" ]; then rendered=$2; shift 2; fi
[ $# -eq 1 ] || usage_error "WORK is required"
work=$1
[ -e "$work" ] && die "$work already exists"
deepaat=$(find_deepaat)
mkdir -p "$work"
if [ -z "$rendered" ]; then
  rendered=$work/rendered
  "$WORKFLOW_ROOT/scripts/render_block.sh" "$rendered"
fi
# The same survey without photos: every option of the rendered one but Render.images.
read -r num_images seed < <(jq -r '"\(.num_images) \(.seed)"' "$rendered/simulation.json")
"$deepaat" simulate --output_path "$work/simulated" --num_images "$num_images" --seed "$seed" \
  --write_plot 0 --Camera.width "$(jq .camera.width "$rendered/simulation.json")" \
  --Camera.height "$(jq .camera.height "$rendered/simulation.json")" \
  --Camera.focal_length_px "$(jq .camera.focal_length_px "$rendered/simulation.json")" \
  --Camera.principal_point_std_px "$(jq .camera.principal_point_std_px "$rendered/simulation.json")" \
  > "$work/simulate.log"

evaluate() {  # evaluate NAME BLOCK: one table row
  local name=$1 block=$2 out=$work/predict_$1
  mkdir -p "$out"
  run_stage "deepaat predict ($name)" "$out.log" "$deepaat" predict --database_path "$block/database.db" \
    --output_path "$out" --Mapper.num_threads 2 >&2
  "$deepaat" evaluate --model_path "$out/0" --reference_path "$block/reference" \
    --labels "$block/labels.txt" --align 1 --json > "$out/evaluate.json"
  jq -r --arg name "$name" --arg n "$num_images" '"| \($name) | \(.registered) / \($n) | \(.outliers.accuracy * 1000 | round / 1000) | \(.outliers.precision * 1000 | round / 1000) | \(.outliers.recall * 1000 | round / 1000) | \(.outliers.f1 * 1000 | round / 1000) | \(.position_error_m.mean * 100 | round / 100) | \(.rotation_error_deg.mean * 100 | round / 100) |"' "$out/evaluate.json"
}
{
  echo "| block ($num_images images, seed $seed) | registered | inlier accuracy | precision | recall | F1 | centre error mean (m) | rotation error mean (deg) |"
  echo "|---|---|---|---|---|---|---|---|"
  evaluate simulated "$work/simulated"
  evaluate rendered "$rendered"
} | tee "$work/bench.md"
