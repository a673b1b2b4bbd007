#!/usr/bin/env bash
# Same models? Two `deepaat` binaries map every shared set (../shared/data:
# brighton_beach, odm_test_data, testerarm) and the integration tests'
# simulated survey (160 images, seed 5; gps_rotavg, network, network with
# the principal point fixed); per run and model `colmap model_analyzer`'s
# registered images, points, observations and mean reprojection error,
# then whether B's figures equal A's (error within 0.001 px).
#   scripts/bench_same_models.sh BIN_A BIN_B [WORK_DIR]
# A refactoring must print "same" for every row.
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: scripts/bench_same_models.sh BIN_A BIN_B [WORK_DIR]" >&2; exit 2; }
bin_a=$1 bin_b=$2
root=$(cd "$(dirname "$0")/.." && pwd)
data=$root/../shared/data
[ -d "$data" ] || { echo "bench_same_models: no shared data at $data" >&2; exit 1; }
work=${3:-$(mktemp -d /tmp/bench_same_models.XXXXXX)}
mkdir -p "$work"
survey=$work/survey
[ -f "$survey/database.db" ] || nice -n 10 "$bin_a" simulate --output_path "$survey" \
  --num_images 160 --seed 5 --Features.num_keypoints 500 --Features.keypoint_noise_px 0.3 \
  --write_plot 0 > "$work/simulate.log"

# figures TAG NAME OUT: one line per model of OUT.
figures() {
  for m in "$3"/*/; do
    [ -f "$m/images.bin" ] || continue
    nice -n 19 colmap model_analyzer --path "$m" 2>&1 | awk -v t="$1" -v n="$2/$(basename "$m")" '
      /Registered images:/ {r=$NF} /Points:/ {p=$NF} /Observations:/ {o=$NF}
      /Mean reprojection error:/ {e=$NF; sub("px", "", e)} END {print t, n, r, p, o, e}'
  done
}
# run TAG BIN NAME DB [FLAGS...]
run() {
  local out=$work/$1/$3
  rm -rf "$out" && mkdir -p "$out"
  nice -n 10 "$2" mapper --database_path "$4" --output_path "$out" "${@:5}" > "$out.log" 2>&1 ||
    { echo "bench_same_models: $2 failed on $3 (see $out.log)" >&2; exit 1; }
  figures "$1" "$3" "$out" >> "$work/$1.txt"
}
variants=("gps_rotavg --DeepAAT.pose_init gps_rotavg --Mapper.ba_refine_principal_point 1"
          "network --DeepAAT.pose_init network --Mapper.ba_refine_principal_point 1"
          "network_pp_fixed --DeepAAT.pose_init network --Mapper.ba_refine_principal_point 0")
for side in a b; do
  bin=$bin_a; [ $side = b ] && bin=$bin_b
  rm -f "$work/$side.txt"
  for set in brighton_beach odm_test_data testerarm; do
    run $side "$bin" $set "$data/$set/database.db" --image_path "$data/$set/images"
  done
  for variant in "${variants[@]}"; do
    read -r name flags <<< "$variant"
    # shellcheck disable=SC2086
    run $side "$bin" "survey_$name" "$survey/database.db" --DeepAAT.max_cluster_size 60 $flags
  done
done
echo "bench_same_models: $(date -u +%FT%TZ); A $bin_a, B $bin_b"
echo "run/model | A: images points observations error_px | B: same | verdict"
paste -d' ' "$work/a.txt" "$work/b.txt" | awk '{
  same = ($3 == $9 && $4 == $10 && $5 == $11 && ($6 - $12 < 0.001 && $12 - $6 < 0.001))
  printf "%s | %s %s %s %s | %s %s %s %s | %s\n", $2, $3, $4, $5, $6, $9, $10, $11, $12, same ? "same" : "DIFFERENT"
}'
