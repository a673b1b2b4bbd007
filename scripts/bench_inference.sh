#!/usr/bin/env bash
# Inference without libtorch (docs/benchmarks.md, "Native forward pass vs
# libtorch"): on this machine, with the shipped width-64 network,
#  1. the native forward pass against libtorch's on the same random
#     130-image / 100k-observation cluster and threads (interleaved runs);
#  2. per data set, `deepaat mapper` with the network and with
#     `--DeepAAT.pose_init gps_rotavg`, interleaved RUNS times: the network's
#     added pose-initialisation time per 100k scored observations (with the
#     rotation guard, and without it: `--DeepAAT.skip_rotation_guard 1`)
#     and the peak memory ratio (/usr/bin/time -v);
#  3. per data set, `colmap mapper` against `deepaat mapper` in the same run
#     (scripts/bench_vs_colmap.sh) and deepaat's stages, its critical path.
#   scripts/bench_inference.sh [BUILD_DIR] [RUNS] [--no_colmap]
# Data sets: ../shared/data/{odm_test_data,testerarm}.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
runs=${2:-3}
colmap=1
[ "${3:-}" = "--no_colmap" ] && colmap=0
deepaat=$build/mapper/cli/deepaat
bench=$build/network/deepaat_bench_network
data=$root/../shared/data
work=$(mktemp -d /tmp/bench_inference.XXXXXX)
trap 'rm -rf "$work"' EXIT
export OMP_WAIT_POLICY=PASSIVE
echo "machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg), $(date -u '+%F %H:%M UTC')"

if [ -x "$bench" ]; then
  echo "== forward pass, native vs libtorch (2 threads)"
  "$bench" --num_threads 2 --speed_observations 100000
else
  echo "== forward pass: $bench not built (a -DDEEPAAT_WITH_TORCH=OFF build has no libtorch)"
fi

# mapper SET TAG FLAGS...: one run; prints "pose_init_s scored_observations peak_kB".
mapper() {
  local set=$1 tag=$2 out=$work/out
  shift 2
  rm -rf "$out" && mkdir -p "$out"
  /usr/bin/time -v -o "$work/time" "$deepaat" mapper --database_path "$data/$set/database.db" \
    --image_path "$data/$set/images" --output_path "$out" "$@" > "$work/$tag.log" 2>&1
  echo "$(awk '/^  network \/ pose init/ {print $5}' "$work/$tag.log")" \
    "$(sed -n 's/.* of \([0-9]*\) scored observations.*/\1/p' "$work/$tag.log")" \
    "$(awk '/Maximum resident/ {print $6}' "$work/time")"
}

for set in odm_test_data testerarm; do
  [ -f "$data/$set/database.db" ] || { echo "skipped $set: not found"; continue; }
  echo "== $set: pose initialisation, network vs gps_rotavg ($runs interleaved runs, min)"
  : > "$work/net" ; : > "$work/noguard" ; : > "$work/gps"
  for i in $(seq "$runs"); do
    mapper "$set" net >> "$work/net"
    mapper "$set" noguard --DeepAAT.skip_rotation_guard 1 >> "$work/noguard"
    mapper "$set" gps --DeepAAT.pose_init gps_rotavg >> "$work/gps"
  done
  awk 'FNR == 1 {f++} {t[f] = (FNR == 1 || $1 < t[f]) ? $1 : t[f]; if ($2 > 0) n = $2;
         m[f] = (FNR == 1 || $3 > m[f]) ? $3 : m[f]}
       END {printf "  pose init: network %.3f s, network without guard %.3f s, gps_rotavg %.3f s; %d scored observations\n", t[1], t[2], t[3], n;
            printf "  added per 100k observations: %.3f s (with the rotation guard), %.3f s (network alone)\n", (t[1] - t[3]) * 1e5 / n, (t[2] - t[3]) * 1e5 / n;
            printf "  peak memory: network %.0f MB, gps_rotavg %.0f MB: %.2fx\n", m[1] / 1024, m[3] / 1024, m[1] / m[3]}' \
    "$work/net" "$work/noguard" "$work/gps"
  if [ "$colmap" = 1 ]; then
    echo "== $set: colmap mapper vs deepaat mapper, same run"
    DEEPAAT_BIN=$deepaat "$root/scripts/bench_vs_colmap.sh" --output_dir "$work/vs_$set" "$data/$set/database.db" \
      "$data/$set/images" | grep -E "Speed ratio|^\|"
    echo "  deepaat's stages (its critical path; one run):"
    grep -E "^  (read \+ tracks|clustering|network / pose init|triangulation|bundle adjustment|image checks|point colours|write|total) " \
      "$work/vs_$set/deepaat/log.txt"
  fi
done
