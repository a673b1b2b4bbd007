#!/usr/bin/env bash
# `colmap mapper` vs `deepaat mapper` on the same databases, same machine,
# one run each: wall time, peak memory (/usr/bin/time -v), registered
# images, points, mean reprojection error (colmap model_analyzer on both
# outputs), speed ratio; then the time breakdown of each deepaat run.
#
# Usage: scripts/bench_mapper.sh [--deepaat BIN] [--sets "a b"] [--pose_init network|gps|gps_rotavg]
#                                [--sim N] [--skip_colmap] [--work DIR]
#   --sim N  also simulate an N-image survey and run both mappers on it
#            (deepaat only when N > 1000: colmap mapper would take hours).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
deepaat=$root/build/mapper/cli/deepaat
data=$root/../shared/data
sets="brighton_beach odm_test_data testerarm"
pose_init=network
sim=0
skip_colmap=0
work=$(mktemp -d /tmp/bench_mapper.XXXXXX)
while [ $# -gt 0 ]; do
  case $1 in
    --deepaat) deepaat=$2; shift 2 ;;
    --sets) sets=$2; shift 2 ;;
    --pose_init) pose_init=$2; shift 2 ;;
    --sim) sim=$2; shift 2 ;;
    --skip_colmap) skip_colmap=1; shift ;;
    --work) work=$2; mkdir -p "$work"; shift 2 ;;
    *) echo "unknown option $1" >&2; exit 1 ;;
  esac
done
threads=$(nproc)
echo "bench_mapper: $(date -u +%FT%TZ), $threads cores, deepaat pose_init=$pose_init, work $work"

# run NAME LOG CMD...: runs CMD under /usr/bin/time -v; prints "wall_s peak_mb".
run() {
  local log=$1; shift
  /usr/bin/time -v "$@" > "$log" 2>&1 || { echo "FAILED: $* (see $log)" >&2; echo "nan nan"; return; }
  local wall peak
  wall=$(grep 'Elapsed (wall clock)' "$log" | awk '{print $NF}' |
         awk -F: '{ if (NF == 3) print $1*3600 + $2*60 + $3; else print $1*60 + $2 }')
  peak=$(grep 'Maximum resident set size' "$log" | awk '{printf "%.0f", $NF / 1024}')
  echo "$wall $peak"
}

# analyze DIR: prints "registered points mean_reprojection_px" (colmap model_analyzer).
analyze() {
  if [ ! -d "$1" ]; then echo "0 0 nan"; return; fi
  colmap model_analyzer --path "$1" 2>&1 |
    awk -F': ' '/Registered images/ {r=$2} /^.*Points:/ {p=$2} /Mean reprojection error/ {e=$2}
                END {sub("px", "", e); print r+0, p+0, e}'
}

# Largest model folder of a colmap mapper output (COLMAP numbers by creation order).
largest_model() {
  local best="" best_n=-1
  for d in "$1"/*/; do
    [ -f "$d/images.bin" ] || continue
    local n; n=$(analyze "$d" | awk '{print $1}')
    if [ "$n" -gt "$best_n" ]; then best=$d; best_n=$n; fi
  done
  echo "${best%/}"
}

rows=()
bench_set() {
  local name=$1 db=$2 images=$3
  local out=$work/$name
  mkdir -p "$out/colmap" "$out/deepaat"
  local c_wall=nan c_peak=nan c_reg=0 c_pts=0 c_err=nan
  if [ "$skip_colmap" = 0 ]; then
    read -r c_wall c_peak < <(run "$out/colmap.log" colmap mapper --database_path "$db" \
      --image_path "$images" --output_path "$out/colmap" --Mapper.num_threads "$threads")
    read -r c_reg c_pts c_err < <(analyze "$(largest_model "$out/colmap")")
  fi
  local d_wall d_peak d_reg d_pts d_err
  read -r d_wall d_peak < <(run "$out/deepaat.log" "$deepaat" mapper --database_path "$db" \
    --image_path "$images" --output_path "$out/deepaat" --Mapper.num_threads "$threads" \
    --DeepAAT.pose_init "$pose_init")
  read -r d_reg d_pts d_err < <(analyze "$out/deepaat/0")
  local ratio
  ratio=$(awk -v c="$c_wall" -v d="$d_wall" 'BEGIN { if (c == "nan" || d == 0) print "n/a"; else printf "%.1fx", c / d }')
  rows+=("| $name | $c_wall | $d_wall | $ratio | $c_peak | $d_peak | $c_reg | $d_reg | $c_pts | $d_pts | $c_err | $d_err |")
  echo "--- $name: deepaat time breakdown"
  sed -n '/^Timing:/,/total/p' "$out/deepaat.log"
}

for name in $sets; do
  [ -f "$data/$name/database.db" ] || { echo "skip $name: $data/$name/database.db absent"; continue; }
  bench_set "$name" "$data/$name/database.db" "$data/$name/images"
done
if [ "$sim" -gt 0 ]; then
  survey=$work/sim$sim
  echo "--- simulating $sim images"
  /usr/bin/time -v "$deepaat" simulate --output_path "$survey" --num_images "$sim" --seed 2026 \
    --write_plot 0 --num_threads "$threads" > "$work/sim$sim.simulate.log" 2>&1
  if [ "$sim" -gt 1000 ]; then skip_colmap=1; fi
  bench_set "sim$sim" "$survey/database.db" "$survey/images"
fi

echo
echo "| set | colmap s | deepaat s | speed-up | colmap MB | deepaat MB | colmap reg | deepaat reg | colmap points | deepaat points | colmap px | deepaat px |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|"
printf '%s\n' "${rows[@]}"
