#!/usr/bin/env bash
# The network alone on the corpus' validation blocks (docs/network.md, "Real
# corpus"): per block with role val and status ok in CORPUS_DIR/manifest.tsv
#   - whole block: `deepaat predict`, then `deepaat evaluate --database_path`
#     (reference put on the GPS, model sim3-aligned to it): rotation median /
#     mean, centre median; the GPS' own centre error after the same alignment
#     (cameras at their GPS positions, as an ECEF model);
#   - clusters as in training (deepaat_bench_network, labels from the
#     reference): outlier F1 against the all-inlier F1, rotation, centres vs GPS.
# Writes WORK_DIR/validation.md (one row per block) and prints it.
#   scripts/bench_validation.sh [--weights W] [--build BUILD_DIR] CORPUS_DIR WORK_DIR
set -euo pipefail
source "$(dirname "$0")/lib/workflow.sh"
USAGE="usage: scripts/bench_validation.sh [--weights W] [--build BUILD_DIR] CORPUS_DIR WORK_DIR"
build=$WORKFLOW_ROOT/build
weights=$WORKFLOW_ROOT/network/weights/deepaat_default.weights
while [ $# -gt 0 ]; do
  case $1 in
    -h|--help) echo "$USAGE"; exit 0 ;;
    --weights|--build)
      [ $# -ge 2 ] || usage_error "$1 needs a value"
      if [ "$1" = --weights ]; then weights=$2; else build=$2; fi
      shift 2 ;;
    -*) usage_error "unknown option $1" ;;
    *) break ;;
  esac
done
[ $# -eq 2 ] || usage_error "CORPUS_DIR and WORK_DIR are required"
corpus=$1 work=$2
manifest=$corpus/manifest.tsv
[ -f "$manifest" ] || die "$manifest does not exist (scripts/build_training_corpus.sh writes it)"
[ -f "$weights" ] || die "weights file $weights does not exist"
deepaat=$build/mapper/cli/deepaat
bench=$build/network/deepaat_bench_network
[ -x "$deepaat" ] && [ -x "$bench" ] || die "no deepaat / deepaat_bench_network in $build (scripts/build.sh)"
export OMP_WAIT_POLICY=PASSIVE
mkdir -p "$work"

# gps_model DATABASE OUT_DIR: a TXT model with every image at its GPS
# position in ECEF (WGS84), identity rotation: an exact Cartesian frame, so
# the evaluate alignment treats it as it treats the network's model.
gps_model() {
  mkdir -p "$2"
  printf '1 SIMPLE_PINHOLE 1000 1000 1000 500 500\n' > "$2/cameras.txt"
  : > "$2/points3D.txt"
  sqlite3 -readonly "file:$1?immutable=1" \
    "SELECT image_id, name, prior_tx, prior_ty, prior_tz FROM images WHERE prior_tx IS NOT NULL;" |
    awk -F'|' '{
      a = 6378137.0; e2 = 6.69437999014e-3; d = atan2(0, -1) / 180
      lat = $3 * d; lon = $4 * d; h = $5
      n = a / sqrt(1 - e2 * sin(lat) ^ 2)
      x = (n + h) * cos(lat) * cos(lon); y = (n + h) * cos(lat) * sin(lon); z = (n * (1 - e2) + h) * sin(lat)
      printf "%d 1 0 0 0 %.4f %.4f %.4f 1 %s\n\n", $1, -x, -y, -z, $2
    }' > "$2/images.txt"
}

table=$work/validation.md
{
  echo "| block | images | predicted | rot median (°) | rot mean (°) | centre median (m) | GPS median (m) | clusters | F1 | all-inlier F1 | cluster rot (°) | cluster pos (m) | cluster GPS (m) |"
  echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
} > "$table"
while IFS=$'\t' read -r name role _ images _ _ _ status; do
  [ "$role" = val ] && [ "$status" = ok ] || continue
  block=$corpus/$name out=$work/$name
  echo "== $name ($images images)"
  rm -rf "$out" && mkdir -p "$out/predict"
  run_stage "  deepaat predict" "$out/predict.log" nice -n 10 "$deepaat" predict \
    --database_path "$block/database.db" --output_path "$out/predict" \
    --DeepAAT.weights_path "$weights" --Mapper.num_threads 2
  evaluate() {  # evaluate MODEL JSON
    "$deepaat" evaluate --model_path "$1" --reference_path "$block/reference" \
      --database_path "$block/database.db" --align 1 --json > "$2"
  }
  evaluate "$out/predict/0" "$out/evaluate.json"
  gps_model "$block/database.db" "$out/gps_model"
  evaluate "$out/gps_model" "$out/gps_evaluate.json"
  read -r registered rot_median rot_mean pos_median < <(jq -r \
    '"\(.registered) \(.rotation_error_deg.median) \(.rotation_error_deg.mean) \(.position_error_m.median)"' \
    "$out/evaluate.json")
  gps_median=$(jq -r '.position_error_m.median' "$out/gps_evaluate.json")
  num_clusters=$(( (images + 129) / 130 > 4 ? 4 : (images + 129) / 130 ))  # ~ every image once
  run_stage "  deepaat_bench_network ($num_clusters clusters)" "$out/bench_network.log" \
    nice -n 10 "$bench" --weights "$weights" --block "$block" --num_clusters "$num_clusters" \
    --min_images 100 --max_images 130 --num_threads 2
  grep -a -E '^  (total|cluster)' "$out/bench_network.log" | sed 's/^/  /' || true
  # The block's "total" line: F1, all-inlier F1, rotation, position, GPS.
  read -r f1 all_f1 c_rot c_pos c_gps < <(sed -n -E \
    's/^  total .* F1 ([0-9.]+) \(all-inlier F1 ([0-9.]+),.* rot ([0-9.]+) deg pos ([0-9.]+) m gps ([0-9.]+) m$/\1 \2 \3 \4 \5/p' \
    "$out/bench_network.log")
  printf '| %s | %s | %s | %.2f | %.2f | %.2f | %.2f | %s | %s | %s | %s | %s | %s |\n' \
    "$name" "$images" "$registered" "$rot_median" "$rot_mean" "$pos_median" "$gps_median" \
    "$num_clusters" "$f1" "$all_f1" "$c_rot" "$c_pos" "$c_gps" >> "$table"
done < <(tail -n +2 "$manifest")
echo "== $table"
cat "$table"
