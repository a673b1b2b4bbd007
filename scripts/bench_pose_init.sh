#!/usr/bin/env bash
# What the network buys (docs/benchmarks.md, "Pose initialisation ablation"):
# `deepaat mapper` on the same databases with each pose initialisation, all
# followed by the same triangulation + BA -- final reprojection error,
# registered images, BA iterations and time, and camera centres / rotations
# against the reference model (`deepaat evaluate`, sim3-aligned).
#   scripts/bench_pose_init.sh [--deepaat BIN] [--work DIR] [--weights W] [--variants RE]
#                              [--mapper_flags "FLAGS"] DIR...
# Each DIR holds database.db, images/ (optional) and reference/ (a COLMAP
# model or a simulated survey's truth): e.g. ../shared/data/testerarm.
# --weights: the network's weights file (default: the shipped one);
# --variants: only the starts whose name matches the extended regex RE;
# --mapper_flags: added to every `deepaat mapper` run (e.g. a flag under test).
# "guard / rejected": from the run report (--report_path), the rotations the
# guard replaced of those the network predicted, and the observations it
# rejected of those it scored.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
deepaat=$root/build/mapper/cli/deepaat
work=$(mktemp -d /tmp/bench_pose_init.XXXXXX)
weights_flags=() variants_re=. mapper_flags=()
while [ $# -gt 0 ]; do
  case $1 in
    --deepaat) deepaat=$2; shift 2 ;;
    --work) work=$2; mkdir -p "$work"; shift 2 ;;
    --weights) weights_flags=(--DeepAAT.weights_path "$2"); shift 2 ;;
    --variants) variants_re=$2; shift 2 ;;
    --mapper_flags) read -r -a mapper_flags <<< "$2"; shift 2 ;;
    -*) echo "unknown option $1" >&2; exit 1 ;;
    *) break ;;
  esac
done
[ $# -gt 0 ] || { echo "usage: scripts/bench_pose_init.sh [--deepaat BIN] [--work DIR] [--weights W] [--variants RE] [--mapper_flags FLAGS] DIR..." >&2; exit 1; }
export OMP_WAIT_POLICY=PASSIVE

# name | mapper flags
VARIANTS="
GPS only (nadir, flight yaw, no outlier rejection)|--DeepAAT.pose_init gps
GPS + averaged pair rotations|--DeepAAT.pose_init gps_rotavg
network, its rotations trusted|--DeepAAT.pose_init network --DeepAAT.skip_rotation_guard 1
network, no outlier rejection|--DeepAAT.pose_init network --DeepAAT.inlier_threshold 0
network, outlier decisions held to the end|--DeepAAT.pose_init network --DeepAAT.skip_outlier_readmission 1
network, rotation guard 5 deg|--DeepAAT.pose_init network --DeepAAT.max_rotation_disagreement_deg 5
network (default: rotation guard 10 deg)|--DeepAAT.pose_init network
"
echo "| set | pose init | registered | mean reproj. px | BA iterations | BA s | total s | centres vs ref. mean m | rotations vs ref. mean deg | guard / rejected |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for dir in "$@"; do
  set_name=$(basename "$dir")
  k=0
  while IFS='|' read -r name flags; do
    [ -z "$name" ] && continue
    k=$((k + 1))
    [[ $name =~ $variants_re ]] || continue
    out=$work/$set_name/$k
    rm -rf "$out" && mkdir -p "$out"
    log=$out.log
    images=()
    [ -d "$dir/images" ] && images=(--image_path "$dir/images")
    # shellcheck disable=SC2086
    if ! "$deepaat" mapper --database_path "$dir/database.db" "${images[@]}" \
        --output_path "$out" --report_path "$out.report.json" "${weights_flags[@]}" $flags "${mapper_flags[@]}" \
        > "$log" 2>&1 || [ ! -d "$out/0" ]; then
      echo "| $set_name | $name | failed: $(grep -m1 -i error "$log" || tail -1 "$log") | | | | | | | |"
      continue
    fi
    registered=$(sed -n 's/^  Registered images: //p' "$log")
    reproj=$(sed -n 's/^  Mean reprojection error: \([0-9.]*\) px/\1/p' "$log")
    iterations=$(grep -o ', [0-9]* iterations' "$log" | awk '{s += $2} END {print s + 0}')
    ba_s=$(awk '/^  bundle adjustment/ {print $3}' "$log")
    total_s=$(awk '/^  total/ {print $2}' "$log")
    agreement=$("$deepaat" evaluate --model_path "$dir/reference" --reference_path "$out/0" \
      --json 2>/dev/null | jq -r '"\(.position_error_m.mean * 1000 | round / 1000) | \(.rotation_error_deg.mean * 1000 | round / 1000)"' ||
      echo "n/a | n/a")
    guard=$(jq -r '[.clusters[]] | if (map(.num_scored_observations) | add // 0) == 0 then "-" else
      "\(map(.replaced_rotations | length) | add) of \(map(.num_initialised) | add) / \(map(.num_rejected_observations) | add) of \(map(.num_scored_observations) | add)" end' \
      "$out.report.json" 2>/dev/null || echo "n/a")
    printf '| %s | %s | %s | %.3f | %s | %s | %s | %s | %s |\n' "$set_name" "$name" "$registered" \
      "$reproj" "$iterations" "$ba_s" "$total_s" "$agreement" "$guard"
  done <<< "$VARIANTS"
done
