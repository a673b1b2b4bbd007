# Shared helpers of the workflow scripts (reconstruct.sh, batch.sh,
# bench_vs_colmap.sh, run_example.sh). Sourced, not run.

WORKFLOW_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)

die() {
  echo "error: $*" >&2
  exit 1
}

# Bad arguments: the message, the usage line, exit 2.
usage_error() {
  [ $# -gt 0 ] && echo "error: $*" >&2
  echo "${USAGE%%$'\n'*}" >&2
  echo "(run with -h for the options)" >&2
  exit 2
}

# Path of the deepaat executable: $DEEPAAT_BIN, else `deepaat` on PATH, else
# the repository's build/ (scripts/build.sh).
find_deepaat() {
  if [ -n "${DEEPAAT_BIN:-}" ]; then
    [ -x "$DEEPAAT_BIN" ] || die "DEEPAAT_BIN=$DEEPAAT_BIN is not an executable"
    echo "$DEEPAAT_BIN"
  elif command -v deepaat > /dev/null 2>&1; then
    command -v deepaat
  elif [ -x "$WORKFLOW_ROOT/build/mapper/cli/deepaat" ]; then
    echo "$WORKFLOW_ROOT/build/mapper/cli/deepaat"
  else
    die "deepaat not found: set DEEPAAT_BIN, put it on PATH or run scripts/build.sh"
  fi
}

require_colmap() {
  command -v colmap > /dev/null 2>&1 || die "colmap not found on PATH (scripts/install_deps.sh installs it)"
}

# Splits a whitespace-separated flag string into the array named $1.
split_flags() {
  local -n out=$1
  read -r -a out <<< "${2:-}"
}

now_s() { date +%s.%N; }
elapsed_s() { awk -v a="$1" -v b="$(now_s)" 'BEGIN { printf "%.1f", b - a }'; }

# run_stage LABEL LOG CMD... : runs CMD with its output in LOG, prints one
# line with the time taken; on failure shows the end of the log and returns
# the command's exit code.
run_stage() {
  local label=$1 log=$2
  shift 2
  local start rc=0
  start=$(now_s)
  echo "$label (log: $log)"
  "$@" > "$log" 2>&1 || rc=$?
  if [ $rc -ne 0 ]; then
    echo "error: $label failed (exit $rc); last lines of $log:" >&2
    tail -n 15 "$log" >&2
    return $rc
  fi
  echo "  done in $(elapsed_s "$start") s"
}

# model_stats MODEL_DIR : prints "registered points observations
# mean_track_length mean_reprojection_px" from `colmap model_analyzer`;
# returns non-zero if the model cannot be read.
model_stats() {
  local out
  out=$(colmap model_analyzer --path "$1" 2>&1) || return 1
  awk '
    /^Registered images:/ { reg = $3 }
    /^Points:/ { pts = $2 }
    /^Observations:/ { obs = $2 }
    /^Mean track length:/ { trk = $4 }
    /^Mean reprojection error:/ { err = $4; sub(/px$/, "", err) }
    END {
      if (reg == "" || pts == "") exit 1
      print reg, pts, obs, trk, err
    }' <<< "$out"
}

# The model folders of a sparse folder (0, 1, ...), in numeric order.
model_dirs() {
  local dir
  for dir in "$1"/*/; do
    dir=$(basename "$dir")
    [[ $dir =~ ^[0-9]+$ ]] && echo "$dir"
  done | sort -n | sed "s|^|$1/|"
}

# Number of images in a COLMAP database (empty if unreadable). COLMAP keeps
# its databases in WAL mode, where even a read-only connection leaves -shm/-wal
# files beside the input; opened immutable instead, unless a WAL holds data.
database_num_images() {
  local uri=$1
  if [ ! -s "$1-wal" ]; then
    uri=${1//%/%25}
    uri=${uri//\?/%3f}
    uri="file:${uri//#/%23}?immutable=1"
  fi
  sqlite3 -readonly "$uri" "SELECT COUNT(*) FROM images;" 2> /dev/null || true
}
