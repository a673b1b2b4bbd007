#!/usr/bin/env bash
# Same models? Two `deepaat` binaries map every shared set (../shared/data:
# brighton_beach, odm_test_data, testerarm), the bundled sample (its
# database made once with colmap, as scripts/reconstruct.sh does) and the
# integration tests' simulated survey (160 images, seed 5; gps_rotavg, network, network with
# the principal point fixed); per run and model `colmap model_analyzer`'s
# registered images, points, observations and mean reprojection error, and
# every image's pose (`colmap model_converter` to TXT, images.txt): for each
# image name registered in A's or B's model, the camera centre difference
# (m; centre = -R^T t, qvec w,x,y,z world->camera) and the rotation
# difference (rad; angle of the relative quaternion, q and -q alike). A row
# is "same" if B's figures equal A's (error within 0.001 px), both register
# the same image names and no image's centre differs by more than 1e-6 m nor
# its rotation by more than 1e-6 rad (maxima over the images both register).
# "bytes same/diff" (cmp of cameras.bin, images.bin, points3D.bin) is for
# information only, not part of the verdict.
#   [REUSE_A=1] scripts/bench_same_models.sh BIN_A BIN_B [WORK_DIR]
# REUSE_A=1 keeps A's earlier outputs (WORK_DIR/a.txt, WORK_DIR/a/ and the
# survey) instead of mapping with BIN_A again, so one baseline can be
# compared with many later builds.
# A refactoring must print "same" for every row.
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: [REUSE_A=1] scripts/bench_same_models.sh BIN_A BIN_B [WORK_DIR]" >&2; exit 2; }
bin_a=$1 bin_b=$2
root=$(cd "$(dirname "$0")/.." && pwd)
data=$root/../shared/data
[ -d "$data" ] || { echo "bench_same_models: no shared data at $data" >&2; exit 1; }
work=${3:-$(mktemp -d /tmp/bench_same_models.XXXXXX)}
mkdir -p "$work"
survey=$work/survey
reuse_a=0
if [ "${REUSE_A:-0}" = 1 ]; then
  if [ ! -f "$work/a.txt" ] || [ ! -d "$work/a" ] || [ ! -f "$survey/database.db" ]; then
    echo "bench_same_models: REUSE_A=1 needs $work/a.txt, $work/a/ and $survey/database.db" >&2; exit 1
  fi
  reuse_a=1
fi
[ -f "$survey/database.db" ] || nice -n 10 "$bin_a" simulate --output_path "$survey" \
  --num_images 160 --seed 5 --Features.num_keypoints 500 --Features.keypoint_noise_px 0.3 \
  --write_plot 0 > "$work/simulate.log"
# The bundled sample's database, made once as scripts/reconstruct.sh makes it.
sample=$work/sample
sample_images=$root/tests/data/rendered_sample/images
if [ ! -f "$sample/database.db" ]; then
  mkdir -p "$sample"
  { nice -n 10 colmap feature_extractor --database_path "$sample/partial.db" \
      --image_path "$sample_images" --ImageReader.camera_model SIMPLE_RADIAL \
      --SiftExtraction.use_gpu 0 &&
    nice -n 10 colmap spatial_matcher --database_path "$sample/partial.db" \
      --SiftMatching.use_gpu 0 --SpatialMatching.max_num_neighbors 30 \
      --SpatialMatching.max_distance 300; } > "$work/sample.log" 2>&1 ||
    { echo "bench_same_models: colmap failed on the sample (see $work/sample.log)" >&2; exit 1; }
  mv "$sample/partial.db" "$sample/database.db"
fi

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
sides="a b"; [ $reuse_a = 1 ] && sides=b
for side in $sides; do
  bin=$bin_a; [ $side = b ] && bin=$bin_b
  rm -f "$work/$side.txt"
  for set in brighton_beach odm_test_data testerarm; do
    run $side "$bin" $set "$data/$set/database.db" --image_path "$data/$set/images"
  done
  run $side "$bin" rendered_sample "$sample/database.db" --image_path "$sample_images"
  for variant in "${variants[@]}"; do
    read -r name flags <<< "$variant"
    # shellcheck disable=SC2086
    run $side "$bin" "survey_$name" "$survey/database.db" --DeepAAT.max_cluster_size 60 $flags
  done
done

# poses A_TXT B_TXT: "MAX_CENTRE_M MAX_ROT_RAD A_ONLY B_ONLY" from two images.txt.
poses() {
  python3 - "$1" "$2" <<'PY'
import math, sys
def read(path):
    # Two lines per image after the '#' header; the second (points, maybe empty) is skipped.
    lines = [l for l in open(path).read().split("\n") if not l.startswith("#")]
    out = {}
    for l in lines[0::2]:
        f = l.split()
        if len(f) < 10:
            continue
        w, x, y, z, tx, ty, tz = map(float, f[1:8])
        n = math.sqrt(w * w + x * x + y * y + z * z)
        w, x, y, z = w / n, x / n, y / n, z / n
        r = [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
             [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
             [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]
        t = (tx, ty, tz)
        c = [-sum(r[j][i] * t[j] for j in range(3)) for i in range(3)]
        out[" ".join(f[9:])] = ((w, x, y, z), c)
    return out
a, b = read(sys.argv[1]), read(sys.argv[2])
max_c = max_r = 0.0
for name in a.keys() & b.keys():
    (qa, ca), (qb, cb) = a[name], b[name]
    max_c = max(max_c, math.dist(ca, cb))
    # conj(qa) * qb; angle = 2 atan2(|v|, |w|) (|w|: q and -q are one rotation).
    wa, va, wb, vb = qa[0], qa[1:], qb[0], qb[1:]
    w = wa * wb + sum(p * q for p, q in zip(va, vb))
    cross = (va[1] * vb[2] - va[2] * vb[1], va[2] * vb[0] - va[0] * vb[2], va[0] * vb[1] - va[1] * vb[0])
    v = [wa * vb[i] - wb * va[i] - cross[i] for i in range(3)]
    max_r = max(max_r, 2 * math.atan2(math.sqrt(sum(e * e for e in v)), abs(w)))
print("%.17g %.17g %d %d" % (max_c, max_r, len(a.keys() - b.keys()), len(b.keys() - a.keys())))
PY
}
txt=$(mktemp -d /tmp/bench_same_models_txt.XXXXXX)
trap 'rm -rf "$txt"' EXIT
# to_txt SIDE NAME: images.txt of WORK_DIR/SIDE/NAME converted under $txt.
to_txt() {
  local out=$txt/$1/$2
  mkdir -p "$out"
  nice -n 10 colmap model_converter --input_path "$work/$1/$2" --output_path "$out" \
    --output_type TXT > "$out.log" 2>&1 ||
    { echo "bench_same_models: model_converter failed on $work/$1/$2 (see $out.log)" >&2; exit 1; }
  echo "$out/images.txt"
}

echo "bench_same_models: $(date -u +%FT%TZ); A $bin_a, B $bin_b$([ $reuse_a = 1 ] && echo " (A reused from $work)")"
echo "run/model | A: images points observations error_px | B: same | max centre diff m, max rotation diff rad | image names | bytes | verdict"
# Rows by model name (A's order, then B's extra), so a model only one side has is a DIFFERENT row.
for name in $(awk '!seen[$2]++ {print $2}' "$work/a.txt" "$work/b.txt"); do
  fa=$(awk -v n="$name" '$2 == n {print $3, $4, $5, $6; exit}' "$work/a.txt")
  fb=$(awk -v n="$name" '$2 == n {print $3, $4, $5, $6; exit}' "$work/b.txt")
  if [ -z "$fa" ] || [ -z "$fb" ]; then
    echo "$name | ${fa:-no model} | ${fb:-no model} | - | - | - | DIFFERENT"
    continue
  fi
  ta=$(to_txt a "$name") tb=$(to_txt b "$name")
  pose=$(poses "$ta" "$tb")
  bytes="same"
  for f in cameras.bin images.bin points3D.bin; do
    cmp -s "$work/a/$name/$f" "$work/b/$name/$f" || bytes="diff"
  done
  echo "$name $fa $fb $pose $bytes" | awk '{
    same = ($2 == $6 && $3 == $7 && $4 == $8 && ($5 - $9 < 0.001 && $9 - $5 < 0.001))
    names = ($12 == 0 && $13 == 0) ? "same" : sprintf("%d A-only, %d B-only", $12, $13)
    same = same && $12 == 0 && $13 == 0 && $10 <= 1e-6 && $11 <= 1e-6
    printf "%s | %s %s %s %s | %s %s %s %s | %.2e %.2e | %s | bytes %s | %s\n", $1, $2, $3, $4, $5,
           $6, $7, $8, $9, $10, $11, names, $14, same ? "same" : "DIFFERENT"
  }'
done
