#!/usr/bin/env bash
# Runs DeepAAT over many inputs, one after the other, never stopping at a
# failure, and writes OUTPUT_DIR/summary.csv and summary.json. Each input is
#   - a COLMAP database file (X.db):            deepaat mapper on it
#   - a folder holding database.db:             deepaat mapper on it (images: FOLDER/images)
#   - a folder of images (or holding images/):  scripts/reconstruct.sh, the whole pipeline
#     (its images count is what feature_extractor put into the workspace database)
# Job NAME writes OUTPUT_DIR/NAME/ (sparse/0, ..., log.txt); inputs are only read.
# Exit status: 0 if every job succeeded, 1 if any failed, 2 on bad arguments.
set -euo pipefail
source "$(dirname "$0")/lib/workflow.sh"

USAGE="usage: scripts/batch.sh --output_dir DIR [options] INPUT... [-- deepaat mapper flags...]

Options:
  --output_dir DIR       where job folders and summary.csv/summary.json go (required)
  --list FILE            read more inputs from FILE, one per line ('#' comments)
  --timeout SECONDS      stop a job after this long and mark it 'timeout' (default: none)
  --reconstruct_args S   flags for scripts/reconstruct.sh (image-folder inputs), e.g.
                         \"--max_image_size 1600\"
  -h, --help             this text
Flags after -- go to every deepaat mapper run."

output_dir="" timeout_s="" reconstruct_args=() mapper_args=() inputs=()
while [ $# -gt 0 ]; do
  case $1 in
    -h|--help) echo "$USAGE"; exit 0 ;;
    --output_dir|--list|--timeout|--reconstruct_args)
      [ $# -ge 2 ] || usage_error "$1 needs a value"
      case $1 in
        --output_dir) output_dir=$2 ;;
        --timeout) timeout_s=$2 ;;
        --reconstruct_args) split_flags reconstruct_args "$2" ;;
        --list)
          [ -f "$2" ] || usage_error "--list file $2 does not exist"
          while IFS= read -r line || [ -n "$line" ]; do
            line=${line%%#*}
            line=$(echo "$line" | xargs)
            [ -n "$line" ] && inputs+=("$line")
          done < "$2" ;;
      esac
      shift 2 ;;
    --) shift; mapper_args=("$@"); break ;;
    -*) usage_error "unknown option $1" ;;
    *) inputs+=("$1"); shift ;;
  esac
done
[ -n "$output_dir" ] || usage_error "--output_dir is required"
[ ${#inputs[@]} -gt 0 ] || usage_error "no INPUT given"
[ -z "$timeout_s" ] || [[ $timeout_s =~ ^[0-9]+$ ]] || usage_error "--timeout expects seconds, got '$timeout_s'"
require_colmap
deepaat=$(find_deepaat)
mkdir -p "$output_dir"
output_dir=$(cd "$output_dir" && pwd)

# Job name from an input path: X.db -> X, .../NAME/database.db -> NAME, folder -> its name.
job_name() {
  local path=${1%/}
  case $(basename "$path") in
    database.db) basename "$(dirname "$path")" ;;
    *.db) basename "$path" .db ;;
    *) basename "$path" ;;
  esac
}

csv_field() { local s=${1//\"/\"\"}; echo "\"$s\""; }
json_string() {
  local s=${1//\\/\\\\}
  s=${s//\"/\\\"}
  s=${s//$'\t'/ }
  echo "\"$s\""
}
json_number() { if [ -n "$1" ]; then echo "$1"; else echo null; fi; }

timed() {  # runs "$@" under the optional timeout
  if [ -n "$timeout_s" ]; then timeout "$timeout_s" "$@"; else "$@"; fi
}

# run_job INPUT JOB_DIR LOG: runs the right pipeline; sets kind and num_images.
run_job() {
  local input=$1 job_dir=$2 log=$3 database="" images=""
  if [ -f "$input" ]; then
    kind=database database=$input
    [ -d "$(dirname "$input")/images" ] && images=$(dirname "$input")/images
  elif [ -f "$input/database.db" ]; then
    kind=database database=$input/database.db
    [ -d "$input/images" ] && images=$input/images
  elif [ -d "$input" ]; then
    kind=images images=$input
    [ -d "$input/images" ] && images=$input/images
  else
    kind=missing
    echo "error: input $input does not exist" > "$log"
    return 1
  fi
  if [ $kind = database ]; then
    num_images=$(database_num_images "$database")
    mkdir -p "$job_dir/sparse"
    local image_flag=()
    [ -n "$images" ] && image_flag=(--image_path "$images")
    timed "$deepaat" mapper --database_path "$database" "${image_flag[@]}" \
      --output_path "$job_dir/sparse" "${mapper_args[@]}" > "$log" 2>&1
  else
    local rc=0
    timed "$WORKFLOW_ROOT/scripts/reconstruct.sh" "${reconstruct_args[@]}" "$images" "$job_dir" \
      "${mapper_args[@]}" > "$log" 2>&1 || rc=$?
    num_images=$(database_num_images "$job_dir/database.db")
    return $rc
  fi
}

declare -A used_names=()
csv=$output_dir/summary.csv
json_rows=()
echo "name,input,kind,status,images,registered,points,mean_reprojection_px,seconds,message" > "$csv"
num_failed=0
printf '%-24s %-8s %7s %10s %8s %9s %8s\n' name status images registered points reproj_px seconds
for input in "${inputs[@]}"; do
  base=$(job_name "$input") name=$base
  k=2
  while [ -n "${used_names[$name]:-}" ]; do name=${base}_$k k=$((k + 1)); done
  used_names[$name]=1
  job_dir=$output_dir/$name
  log=$job_dir/log.txt
  kind="" num_images="" registered="" points="" reprojection="" message="" rc=0
  start=$(now_s)
  if [ -e "$job_dir" ]; then
    status=failed message="output $job_dir exists (remove it or use another --output_dir)"
  else
    mkdir -p "$job_dir"
    run_job "$input" "$job_dir" "$log" || rc=$?
    status=ok
    if [ $rc -eq 124 ] && [ -n "$timeout_s" ]; then
      status=timeout message="stopped after $timeout_s s"
    elif [ $rc -ne 0 ]; then
      status=failed
      # The last error line is the root cause (reconstruct.sh prints its stage first).
      message=$(grep '^error:' "$log" | tail -n 1 | cut -c8- || true)
      [ -n "$message" ] || message="exit $rc; see $log"
    elif ! read -r registered points _ _ reprojection < <(model_stats "$job_dir/sparse/0"); then
      status=failed message="no readable model in $job_dir/sparse/0"
    fi
  fi
  seconds=$(elapsed_s "$start")
  [ $status = ok ] || num_failed=$((num_failed + 1))
  printf '%-24s %-8s %7s %10s %8s %9s %8s %s\n' "$name" "$status" "${num_images:--}" \
    "${registered:--}" "${points:--}" "${reprojection:--}" "$seconds" "$message"
  echo "$(csv_field "$name"),$(csv_field "$input"),$kind,$status,$num_images,$registered,$points,$reprojection,$seconds,$(csv_field "$message")" >> "$csv"
  json_rows+=("{\"name\": $(json_string "$name"), \"input\": $(json_string "$input"), \"kind\": $(json_string "$kind"), \"status\": \"$status\", \"images\": $(json_number "$num_images"), \"registered\": $(json_number "$registered"), \"points\": $(json_number "$points"), \"mean_reprojection_px\": $(json_number "$reprojection"), \"seconds\": $seconds, \"message\": $(json_string "$message")}")
done

{
  echo "["
  for i in "${!json_rows[@]}"; do
    sep=","
    [ "$i" -eq $((${#json_rows[@]} - 1)) ] && sep=""
    echo "  ${json_rows[$i]}$sep"
  done
  echo "]"
} > "$output_dir/summary.json"
echo "batch: ${#inputs[@]} jobs, $num_failed failed; summary in $csv and $output_dir/summary.json"
[ $num_failed -eq 0 ]
