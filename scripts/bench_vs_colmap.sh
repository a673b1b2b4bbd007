#!/usr/bin/env bash
# `colmap mapper` vs `deepaat mapper` on the same database, side by side:
# wall and CPU time, peak memory (/usr/bin/time -v), registered images, points, mean
# reprojection error (colmap model_analyzer), the agreement of the two models
# (camera centres / rotations after aligning COLMAP's model onto DeepAAT's
# georeferenced one: `deepaat evaluate`) and the speed ratio. Each mapper
# reads its own copy of the database; the input is checked unchanged.
set -euo pipefail
source "$(dirname "$0")/lib/workflow.sh"

USAGE="usage: scripts/bench_vs_colmap.sh [options] DATABASE IMAGES

Options:
  --output_dir DIR    work folder (default: a new folder under \${TMPDIR:-/tmp}); gets
                      colmap/, deepaat/ (database copy, sparse/, log, time.txt),
                      bench.md and bench.json
  --name NAME         data set name in the table (default: from the path)
  --num_threads N     --Mapper.num_threads of both mappers (default -1: all cores)
  --colmap_args S     extra flags for colmap mapper
  --deepaat_args S    extra flags for deepaat mapper
  -h, --help          this text"

output_dir="" name="" num_threads=-1 colmap_args=() deepaat_args=()
while [ $# -gt 0 ]; do
  case $1 in
    -h|--help) echo "$USAGE"; exit 0 ;;
    --output_dir|--name|--num_threads|--colmap_args|--deepaat_args)
      [ $# -ge 2 ] || usage_error "$1 needs a value"
      case $1 in
        --output_dir) output_dir=$2 ;;
        --name) name=$2 ;;
        --num_threads) num_threads=$2 ;;
        --colmap_args) split_flags colmap_args "$2" ;;
        --deepaat_args) split_flags deepaat_args "$2" ;;
      esac
      shift 2 ;;
    -*) usage_error "unknown option $1" ;;
    *) break ;;
  esac
done
[ $# -eq 2 ] || usage_error "DATABASE and IMAGES are required"
database=$1 images=$2
[[ $num_threads =~ ^-?[0-9]+$ ]] || usage_error "--num_threads expects an integer, got '$num_threads'"
[ -f "$database" ] || die "database $database does not exist"
[ -d "$images" ] || die "IMAGES folder $images does not exist"
[ -x /usr/bin/time ] || die "/usr/bin/time missing: install Debian 'time' (scripts/install_deps.sh)"
command -v jq > /dev/null || die "jq missing (scripts/install_deps.sh installs it)"
require_colmap
deepaat=$(find_deepaat)
if [ -z "$name" ]; then
  name=$(basename "$database" .db)
  [ "$name" = database ] && name=$(basename "$(cd "$(dirname "$database")" && pwd)")
fi
if [ -z "$output_dir" ]; then
  output_dir=$(mktemp -d "${TMPDIR:-/tmp}/bench_vs_colmap.XXXXXX")
else
  [ ! -e "$output_dir/bench.md" ] || die "$output_dir already holds a benchmark (bench.md)"
  mkdir -p "$output_dir"
fi
output_dir=$(cd "$output_dir" && pwd)
input_checksum=$(sha256sum < "$database")
num_images=$(database_num_images "$database")

# Wall time (s), peak memory (MB) and CPU time (user + system, s) from a
# /usr/bin/time -v report.
time_figures() {
  awk -F': ' '
    /User time|System time/ { cpu += $2 }
    /Elapsed \(wall clock\) time/ {
      n = split($2, part, ":"); wall = 0
      for (i = 1; i <= n; ++i) wall = wall * 60 + part[i]
    }
    /Maximum resident set size/ { rss_mb = $2 / 1024 }
    END { printf "%.2f %.0f %.2f\n", wall, rss_mb, cpu }' "$1"
}

# run_mapper WHICH CMD...: in output_dir/WHICH with its own database copy.
run_mapper() {
  local which=$1 dir=$output_dir/$1
  shift
  mkdir -p "$dir/sparse"
  cp "$database" "$dir/database.db"
  [ -s "$database-wal" ] && cp "$database-wal" "$dir/database.db-wal"
  echo "$which mapper (log: $dir/log.txt)"
  /usr/bin/time -v -o "$dir/time.txt" "$@" --database_path "$dir/database.db" \
    --image_path "$(cd "$images" && pwd)" --output_path "$dir/sparse" \
    --Mapper.num_threads "$num_threads" > "$dir/log.txt" 2>&1
}

# The model with the most registered images (COLMAP may write several).
best_model() {
  local best="" best_registered=-1 model registered
  while IFS= read -r model; do
    registered=$(model_stats "$model" | cut -d' ' -f1) || continue
    if [ "$registered" -gt "$best_registered" ]; then best=$model best_registered=$registered; fi
  done < <(model_dirs "$1")
  echo "$best"
}

failed=0
declare -A wall mem cpu reg pts obs err model_of
for which in colmap deepaat; do
  rc=0
  if [ $which = colmap ]; then
    run_mapper colmap colmap mapper "${colmap_args[@]}" || rc=$?
  else
    run_mapper deepaat "$deepaat" mapper "${deepaat_args[@]}" || rc=$?
  fi
  read -r "wall[$which]" "mem[$which]" "cpu[$which]" < <(time_figures "$output_dir/$which/time.txt")
  model=$(best_model "$output_dir/$which/sparse")
  if [ $rc -ne 0 ] || [ -z "$model" ]; then
    echo "error: $which mapper failed (exit $rc) or wrote no model; see $output_dir/$which/log.txt" >&2
    tail -n 5 "$output_dir/$which/log.txt" >&2
    failed=1
    continue
  fi
  echo "  ${wall[$which]} s, ${mem[$which]} MB, CPU ${cpu[$which]} s, model $model"
  read -r "reg[$which]" "pts[$which]" "obs[$which]" _ "err[$which]" < <(model_stats "$model")
  model_of[$which]=$model
done

agreement="" evaluation="{}"
if [ $failed -eq 0 ]; then
  # COLMAP's model (arbitrary frame) aligned onto DeepAAT's (ENU metres).
  evaluation=$("$deepaat" evaluate --model_path "${model_of[colmap]}" --reference_path "${model_of[deepaat]}" \
    --json 2> "$output_dir/evaluate.log") || { evaluation="{}"; failed=1
      echo "error: deepaat evaluate failed; see $output_dir/evaluate.log" >&2; }
  agreement=$(jq -r '"\(.common_images) common images: camera centres mean \(.position_error_m.mean * 100 | round / 100) m, median \(.position_error_m.median * 100 | round / 100) m, max \(.position_error_m.max * 100 | round / 100) m; rotations mean \(.rotation_error_deg.mean * 100 | round / 100) deg, max \(.rotation_error_deg.max * 100 | round / 100) deg"' <<< "$evaluation" 2> /dev/null || true)
fi
ratio=$(awk -v c="${wall[colmap]:-}" -v d="${wall[deepaat]:-}" \
  'BEGIN { if (c > 0 && d > 0) printf "%.1f", c / d; else print "n/a" }')

row() { printf '| %s | %s | %s |\n' "$1" "${2:--}" "${3:--}"; }
{
  echo "### $name ($num_images images)"
  echo
  echo "| | colmap mapper | deepaat mapper |"
  echo "|---|---|---|"
  row "wall time (s)" "${wall[colmap]:-}" "${wall[deepaat]:-}"
  row "CPU time, user + system (s)" "${cpu[colmap]:-}" "${cpu[deepaat]:-}"
  row "peak memory (MB)" "${mem[colmap]:-}" "${mem[deepaat]:-}"
  row "registered images" "${reg[colmap]:+${reg[colmap]}/$num_images}" "${reg[deepaat]:+${reg[deepaat]}/$num_images}"
  row "points" "${pts[colmap]:-}" "${pts[deepaat]:-}"
  row "observations" "${obs[colmap]:-}" "${obs[deepaat]:-}"
  row "mean reprojection error (px)" "${err[colmap]:-}" "${err[deepaat]:-}"
  echo
  echo "Speed ratio (colmap / deepaat wall time): ${ratio}x"
  echo "Agreement (COLMAP's model sim3-aligned onto DeepAAT's): ${agreement:-n/a}"
} | tee "$output_dir/bench.md"

jq -n --arg name "$name" --argjson images "${num_images:-null}" --arg ratio "$ratio" \
  --argjson evaluation "$evaluation" \
  --arg cc "${cpu[colmap]:-}" --arg dc "${cpu[deepaat]:-}" \
  --arg cw "${wall[colmap]:-}" --arg cm "${mem[colmap]:-}" --arg cr "${reg[colmap]:-}" \
  --arg cp "${pts[colmap]:-}" --arg ce "${err[colmap]:-}" \
  --arg dw "${wall[deepaat]:-}" --arg dm "${mem[deepaat]:-}" --arg dr "${reg[deepaat]:-}" \
  --arg dp "${pts[deepaat]:-}" --arg de "${err[deepaat]:-}" '
  def num: if . == "" then null else tonumber end;
  {name: $name, images: $images, speed_ratio: ($ratio | if . == "n/a" then null else tonumber end),
   colmap: {seconds: ($cw | num), cpu_seconds: ($cc | num), peak_memory_mb: ($cm | num), registered: ($cr | num),
            points: ($cp | num), mean_reprojection_error_px: ($ce | num)},
   deepaat: {seconds: ($dw | num), cpu_seconds: ($dc | num), peak_memory_mb: ($dm | num), registered: ($dr | num),
             points: ($dp | num), mean_reprojection_error_px: ($de | num)},
   agreement: ($evaluation | del(.per_image))}' > "$output_dir/bench.json"

[ "$(sha256sum < "$database")" = "$input_checksum" ] || die "the input database $database changed"
echo "bench: results in $output_dir (bench.md, bench.json)"
exit $failed
