#!/usr/bin/env bash
# Rendered-block benchmark: renders a block (scripts/render_block.sh: photos,
# real SIFT + spatial matching by COLMAP, labels), then runs `colmap mapper`
# and `deepaat mapper` on copies of its database in the same run and
# compares both with the exact truth (`deepaat evaluate --align 1`: sim3 onto
# the true ENU poses): registered images, camera centre and rotation errors,
# wall time; plus the render time per image. Table in WORK/bench.md.
set -euo pipefail
source "$(dirname "$0")/lib/workflow.sh"

USAGE="usage: scripts/bench_render.sh WORK [scripts/render_block.sh options]

WORK must not exist; it gets block/ (scripts/render_block.sh, default 100 images),
colmap/, deepaat/ and bench.md. Mapper threads: \$NUM_THREADS (default 2). Both mappers
get the same camera refinement: principal point refined iff \$REFINE_PRINCIPAL_POINT=1
(default 0, both mappers' default)."
case ${1:-} in -h|--help) echo "$USAGE"; exit 0 ;; -*|"") usage_error "WORK is required" ;; esac
work=$1
shift
num_threads=${NUM_THREADS:-2}
refine_pp=${REFINE_PRINCIPAL_POINT:-0}
[ -e "$work" ] && die "$work already exists"
require_colmap
deepaat=$(find_deepaat)
mkdir -p "$work"
block=$work/block
"$WORKFLOW_ROOT/scripts/render_block.sh" --num_threads "$num_threads" "$@" "$block"
num_images=$(awk '$1 == "num_images" { print $2 }' "$block/timing.txt")

run_mapper() {  # run_mapper NAME CMD...: timed, on its own database copy
  local name=$1
  shift
  mkdir -p "$work/$name/sparse"
  cp "$block/database.db" "$work/$name/database.db"
  local start
  start=$(now_s)
  run_stage "$name mapper" "$work/$name/mapper.log" "$@"
  elapsed_s "$start" > "$work/$name/wall_s.txt"
}
run_mapper colmap colmap mapper --database_path "$work/colmap/database.db" \
  --image_path "$block/images" --output_path "$work/colmap/sparse" \
  --Mapper.num_threads "$num_threads" --Mapper.ba_refine_principal_point "$refine_pp"
run_mapper deepaat "$deepaat" mapper --database_path "$work/deepaat/database.db" \
  --image_path "$block/images" --output_path "$work/deepaat/sparse" \
  --Mapper.num_threads "$num_threads" --Mapper.ba_refine_principal_point "$refine_pp"

row() {  # row NAME: one table row against the truth
  local name=$1 model=$work/$1/sparse/0 json
  [ -d "$model" ] || { echo "| $name | no model | | | | |"; return; }
  json=$("$deepaat" evaluate --model_path "$model" --reference_path "$block/reference" --align 1 --json)
  echo "$json" > "$work/$name/evaluate.json"
  jq -r --arg name "$name" --arg wall "$(cat "$work/$name/wall_s.txt")" --arg n "$num_images" \
    '"| \($name) mapper | \(.registered) / \($n) | \(.position_error_m.mean * 100 | round / 100 * 1) | \(.position_error_m.max * 100 | round / 100) | \(.rotation_error_deg.mean * 1000 | round / 1000) | \($wall) |"' <<< "$json"
}
render_s=$(awk '$1 == "render_s" { print $2 }' "$block/timing.txt")
{
  echo "Rendered block: $num_images images ($*), $num_threads threads, principal point refined: $refine_pp;" \
       "render $render_s s ($(awk -v s="$render_s" -v n="$num_images" 'BEGIN { printf "%.2f", s / n }') s per image incl. simulation and JPEG/EXIF)"
  grep -h "^label:" "$block/logs/label.log" || true
  echo
  echo "| mapper | registered | centre error mean (m) | centre error max (m) | rotation error mean (deg) | wall (s) |"
  echo "|---|---|---|---|---|---|"
  row colmap
  row deepaat
} | tee "$work/bench.md"
