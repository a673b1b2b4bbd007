#!/usr/bin/env bash
# Before/after of a change on a machine whose speed drifts: two `deepaat`
# binaries run interleaved (A, B, A, B, ...) on the same data set, RUNS
# times each; per binary the minimum and median wall time, the mapper's
# stage times of its median run, and its mean reprojection error (which a
# pure speed change must leave identical).
#   scripts/bench_ab.sh BIN_A BIN_B DIR [RUNS] [-- MAPPER FLAGS...]
# DIR holds database.db and images/ (e.g. ../shared/data/odm_test_data);
# RUNS defaults to 3. Build A from the old commit, copy it aside, rebuild B.
set -euo pipefail
usage="usage: scripts/bench_ab.sh BIN_A BIN_B DIR [RUNS] [-- MAPPER FLAGS...]"
[ $# -ge 3 ] || { echo "$usage" >&2; exit 2; }
bin_a=$1 bin_b=$2 dir=$3
shift 3
runs=3
if [ $# -gt 0 ] && [ "$1" != "--" ]; then runs=$1; shift; fi
[ $# -gt 0 ] && [ "$1" = "--" ] && shift
for bin in "$bin_a" "$bin_b"; do
  [ -x "$bin" ] || { echo "bench_ab: $bin is not an executable" >&2; exit 1; }
done
[ -f "$dir/database.db" ] || { echo "bench_ab: $dir/database.db not found" >&2; exit 1; }
work=$(mktemp -d /tmp/bench_ab.XXXXXX)
trap 'rm -rf "$work"' EXIT

# run BIN LOG: one mapper run; prints "wall read pose triangulation ba total error".
run() {
  local out=$work/out
  rm -rf "$out" && mkdir -p "$out"
  /usr/bin/time -f "%e" -o "$work/wall" "$1" mapper --database_path "$dir/database.db" \
    --image_path "$dir/images" --output_path "$out" "${@:3}" > "$2" 2>&1 ||
    { echo "bench_ab: $1 failed (see $2)" >&2; exit 1; }
  echo "$(cat "$work/wall")" \
    "$(awk '/^  read \+ tracks/ {r=$4} /^  network \/ pose init/ {p=$5} /^  triangulation/ {t=$2}
            /^  bundle adjustment/ {b=$3} /^  total/ {o=$2} END {print r, p, t, b, o}' "$2")" \
    "$(sed -n 's/^  Mean reprojection error: \([0-9.]*\) px/\1/p' "$2")"
}

for i in $(seq "$runs"); do
  run "$bin_a" "$work/a$i.log" "$@" >> "$work/a.txt"
  run "$bin_b" "$work/b$i.log" "$@" >> "$work/b.txt"
done
echo "bench_ab: $(date -u +%FT%TZ), $(basename "$dir"), $runs runs each, interleaved"
for side in a b; do
  bin=$bin_a; [ $side = b ] && bin=$bin_b
  sort -n "$work/$side.txt" | awk -v name="$side $bin" '
    { w[NR] = $0 }
    END {
      split(w[1], first, " "); m = int((NR + 1) / 2); split(w[m], med, " ")
      printf "%s: wall min %.2f s, median %.2f s | median run: read %s, pose init %s, ", name, first[1], med[1], med[2], med[3]
      printf "triangulation %s, BA %s, in-process %s s | mean reprojection %s px\n", med[4], med[5], med[6], med[7]
    }'
done
