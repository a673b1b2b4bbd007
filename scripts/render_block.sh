#!/usr/bin/env bash
# A rendered training / test block: `deepaat simulate --Render.images 1`
# photos -> colmap feature_extractor (real SIFT, EXIF GPS and focal) ->
# colmap spatial_matcher -> `deepaat label`. OUTPUT then has the layout of a
# pure-simulation block (database.db, reference/, labels.txt, gps.txt) plus
# images/, so `deepaat train`, `predict`, `evaluate` and mapper benchmarks
# read it as they read simulated blocks.
set -euo pipefail
source "$(dirname "$0")/lib/workflow.sh"

USAGE="usage: scripts/render_block.sh [options] OUTPUT [deepaat simulate flags...]

Options (before OUTPUT):
  --num_images N     images (default 100)
  --seed S           simulation seed (default 1)
  --num_threads N    threads of every stage (default 2)
  --max_num_features N  SIFT features per image (default 8192, COLMAP's; the
                     shared sets' and the corpus' recipe is 2048)
  --max_num_neighbors N, --max_distance M
                     spatial matcher neighbours and radius in metres (default 20 and
                     150; the corpus' recipe is 30 and 300, which a block flown
                     above ~150 m needs to match across its strips)
  -h, --help         this text
Photos are 1000x750 px (f = 850 px, SIMPLE_RADIAL k = -0.02) unless the trailing
flags say otherwise; OUTPUT must not exist. Timings go to OUTPUT/timing.txt."

num_images=100 seed=1 num_threads=2 max_num_features=8192 max_num_neighbors=20 max_distance=150
while [ $# -gt 0 ]; do
  case $1 in
    -h|--help) echo "$USAGE"; exit 0 ;;
    --num_images|--seed|--num_threads|--max_num_features|--max_num_neighbors|--max_distance)
      [ $# -ge 2 ] || usage_error "$1 needs a value"
      case $1 in
        --num_images) num_images=$2 ;;
        --seed) seed=$2 ;;
        --num_threads) num_threads=$2 ;;
        --max_num_features) max_num_features=$2 ;;
        --max_num_neighbors) max_num_neighbors=$2 ;;
        --max_distance) max_distance=$2 ;;
      esac
      shift 2 ;;
    -*) usage_error "unknown option $1" ;;
    *) break ;;
  esac
done
[ $# -ge 1 ] || usage_error "OUTPUT is required"
out=$1
shift
[ -e "$out" ] && die "$out already exists"
require_colmap
deepaat=$(find_deepaat)

partial=$out.partial-$$
trap 'rm -rf "$partial"' EXIT
mkdir -p "$(dirname "$out")"
start=$(now_s)
run_stage "[1/4] deepaat simulate --Render.images 1" "$(dirname "$out")/.render_block_$$.log" \
  "$deepaat" simulate --output_path "$partial" --num_images "$num_images" --seed "$seed" \
  --num_threads "$num_threads" --write_plot 0 \
  --Camera.width 1000 --Camera.height 750 --Camera.focal_length_px 850 \
  --Camera.principal_point_std_px 2.5 --Render.images 1 "$@"
mkdir -p "$partial/logs"
mv "$(dirname "$out")/.render_block_$$.log" "$partial/logs/simulate.log"
render_s=$(elapsed_s "$start")
start=$(now_s)
run_stage "[2/4] colmap feature_extractor" "$partial/logs/feature_extractor.log" \
  colmap feature_extractor --database_path "$partial/database.db" --image_path "$partial/images" \
  --ImageReader.single_camera 1 --SiftExtraction.max_num_features "$max_num_features" \
  --SiftExtraction.use_gpu 0 --SiftExtraction.num_threads "$num_threads"
run_stage "[3/4] colmap spatial_matcher" "$partial/logs/spatial_matcher.log" \
  colmap spatial_matcher --database_path "$partial/database.db" \
  --SiftMatching.use_gpu 0 --SiftMatching.num_threads "$num_threads" \
  --SpatialMatching.max_num_neighbors "$max_num_neighbors" --SpatialMatching.max_distance "$max_distance"
colmap_s=$(elapsed_s "$start")
start=$(now_s)
run_stage "[4/4] deepaat label" "$partial/logs/label.log" \
  "$deepaat" label --survey_path "$partial" --database_path "$partial/database.db"
label_s=$(elapsed_s "$start")
printf 'render_s %s\ncolmap_features_matching_s %s\nlabel_s %s\nnum_images %s\n' \
  "$render_s" "$colmap_s" "$label_s" "$num_images" > "$partial/timing.txt"
grep -h "^label:" "$partial/logs/label.log" || true
mv "$partial" "$out"
trap - EXIT
echo "render_block: $out (render $render_s s, COLMAP features + matching $colmap_s s, labels $label_s s)"
