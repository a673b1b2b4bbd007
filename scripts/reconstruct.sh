#!/usr/bin/env bash
# Images to a georeferenced COLMAP sparse model, the way COLMAP users run it:
#   colmap feature_extractor (GPS priors from EXIF) -> colmap spatial_matcher
#   -> deepaat mapper -> [colmap bundle_adjuster] -> colmap model_analyzer
# Workspace layout as `colmap automatic_reconstructor`: WORKSPACE/database.db,
# WORKSPACE/sparse/0 (further components sparse/1, ...), plus WORKSPACE/logs/.
set -euo pipefail
source "$(dirname "$0")/lib/workflow.sh"

USAGE="usage: scripts/reconstruct.sh [options] IMAGES WORKSPACE [deepaat mapper flags...]

Options (before IMAGES):
  --camera_model NAME       COLMAP camera model (default SIMPLE_RADIAL); images with
                            the same EXIF camera share one camera, as in COLMAP
  --max_image_size N        SIFT image size (default 3200, COLMAP's)
  --max_num_features N      SIFT features per image (default 8192, COLMAP's)
  --max_num_neighbors N     spatial matcher neighbours (default 30)
  --max_distance M          spatial matcher radius in metres (default 300)
  --num_threads N           threads of every stage (default -1: all cores)
  --bundle_adjust           refine sparse/0 with colmap bundle_adjuster afterwards
  --colmap_extract_args S   extra flags for colmap feature_extractor
  --colmap_match_args S     extra flags for colmap spatial_matcher
  --colmap_ba_args S        extra flags for colmap bundle_adjuster
  --deepaat_args S          extra flags for deepaat mapper (as the trailing flags)
  -v, --verbose             stream every stage's output (always kept in WORKSPACE/logs)
  -h, --help                this text
S is a whitespace-separated flag list, e.g. --deepaat_args \"--DeepAAT.max_cluster_size 50\".
deepaat is \$DEEPAAT_BIN, else on PATH, else build/mapper/cli/deepaat."

camera_model=SIMPLE_RADIAL
max_image_size=3200
max_num_features=8192
max_num_neighbors=30
max_distance=300
num_threads=-1
bundle_adjust=0
verbose=0
extract_args=() match_args=() ba_args=() deepaat_args=()

while [ $# -gt 0 ]; do
  case $1 in
    -h|--help) echo "$USAGE"; exit 0 ;;
    -v|--verbose) verbose=1; shift ;;
    --bundle_adjust) bundle_adjust=1; shift ;;
    --camera_model|--max_image_size|--max_num_features|--max_num_neighbors|--max_distance|\
    --num_threads|--colmap_extract_args|--colmap_match_args|--colmap_ba_args|--deepaat_args)
      [ $# -ge 2 ] || usage_error "$1 needs a value"
      case $1 in
        --camera_model) camera_model=$2 ;;
        --max_image_size) max_image_size=$2 ;;
        --max_num_features) max_num_features=$2 ;;
        --max_num_neighbors) max_num_neighbors=$2 ;;
        --max_distance) max_distance=$2 ;;
        --num_threads) num_threads=$2 ;;
        --colmap_extract_args) split_flags extract_args "$2" ;;
        --colmap_match_args) split_flags match_args "$2" ;;
        --colmap_ba_args) split_flags ba_args "$2" ;;
        --deepaat_args) split_flags deepaat_args "$2" ;;
      esac
      shift 2 ;;
    --) shift; break ;;
    -*) usage_error "unknown option $1 (deepaat mapper flags go after IMAGES WORKSPACE)" ;;
    *) break ;;
  esac
done
[ $# -ge 2 ] || usage_error "IMAGES and WORKSPACE are required"
images=$1 workspace=$2
shift 2
deepaat_args+=("$@")
for n in "$max_image_size" "$max_num_features" "$max_num_neighbors" "$max_distance"; do
  [[ $n =~ ^[0-9]+$ ]] || usage_error "expected a positive number, got '$n'"
done
[[ $num_threads =~ ^-?[0-9]+$ ]] || usage_error "--num_threads expects an integer, got '$num_threads'"

[ -d "$images" ] || die "IMAGES folder $images does not exist"
[ -n "$(find "$images" -type f -print -quit)" ] || die "IMAGES folder $images holds no files"
require_colmap
deepaat=$(find_deepaat)

# Bad mapper flags or unusable weights fail now, not after feature extraction
# and matching: with everything else right, the only error is the missing
# database of this dry run.
check_dir=$(mktemp -d)
flag_check=$("$deepaat" mapper --database_path "$check_dir/flag_check.db" --output_path "$check_dir" \
  "${deepaat_args[@]}" 2>&1) && rc=0 || rc=$?
rm -rf "$check_dir"
if [ $rc -ne 1 ] || ! grep -q '^error: .*flag_check\.db' <<< "$flag_check"; then
  reason=$(grep -m1 '^error: ' <<< "$flag_check" | cut -c8-) ||
    reason=$(grep -m1 -v '^ *$' <<< "$flag_check")
  die "deepaat mapper cannot run with the flags '${deepaat_args[*]}': $reason"
fi

images=$(cd "$images" && pwd)
mkdir -p "$workspace"
workspace=$(cd "$workspace" && pwd)
database=$workspace/database.db
sparse=$workspace/sparse
logs=$workspace/logs
[ -e "$sparse/0" ] && die "$sparse/0 already exists: use a new WORKSPACE or remove $sparse"
mkdir -p "$sparse" "$logs"
[ -e "$database" ] && echo "note: reusing $database (COLMAP skips images and pairs it already has)"

stage() {  # stage LABEL LOGNAME CMD...
  local label=$1 log=$logs/$2.log
  shift 2
  if [ $verbose -eq 1 ]; then
    echo "$label"
    "$@" 2>&1 | tee "$log"
  else
    run_stage "$label" "$log" "$@"
  fi
}

start=$(now_s)
echo "reconstruct: $images -> $workspace"
stage "[1/4] colmap feature_extractor" feature_extractor \
  colmap feature_extractor --database_path "$database" --image_path "$images" \
  --ImageReader.camera_model "$camera_model" \
  --SiftExtraction.use_gpu 0 --SiftExtraction.num_threads "$num_threads" \
  --SiftExtraction.max_image_size "$max_image_size" \
  --SiftExtraction.max_num_features "$max_num_features" "${extract_args[@]}"

stage "[2/4] colmap spatial_matcher" spatial_matcher \
  colmap spatial_matcher --database_path "$database" \
  --SiftMatching.use_gpu 0 --SiftMatching.num_threads "$num_threads" \
  --SpatialMatching.max_num_neighbors "$max_num_neighbors" \
  --SpatialMatching.max_distance "$max_distance" "${match_args[@]}"

stage "[3/4] deepaat mapper" deepaat_mapper \
  "$deepaat" mapper --database_path "$database" --image_path "$images" \
  --output_path "$sparse" --Mapper.num_threads "$num_threads" "${deepaat_args[@]}"
[ -d "$sparse/0" ] || die "deepaat mapper wrote no model (see $logs/deepaat_mapper.log)"

if [ $bundle_adjust -eq 1 ]; then
  # Into a staging folder first, so sparse/0 is never half-written.
  staging=$sparse/.0.bundle_adjuster
  rm -rf "$staging" && mkdir -p "$staging"
  stage "[3b] colmap bundle_adjuster on sparse/0" bundle_adjuster \
    colmap bundle_adjuster --input_path "$sparse/0" --output_path "$staging" "${ba_args[@]}"
  for side_file in "$sparse/0"/*; do  # e.g. origin.txt; colmap writes the model as BIN
    case $(basename "$side_file") in
      cameras.*|images.*|points3D.*) ;;
      *) cp "$side_file" "$staging/" ;;
    esac
  done
  mv "$sparse/0" "$sparse/.0.before_bundle_adjuster"
  mv "$staging" "$sparse/0"
  rm -rf "$sparse/.0.before_bundle_adjuster"
fi

echo "[4/4] colmap model_analyzer"
num_images=$(database_num_images "$database")
while IFS= read -r model; do
  read -r registered points observations track_length reprojection < <(model_stats "$model") ||
    die "colmap model_analyzer cannot read $model"
  echo "  $model: $registered/$num_images images registered, $points points," \
       "$observations observations, mean track length $track_length," \
       "mean reprojection error $reprojection px"
done < <(model_dirs "$sparse")
echo "reconstruct: done in $(elapsed_s "$start") s; model in $sparse/0"
