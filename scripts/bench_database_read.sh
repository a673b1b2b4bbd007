#!/usr/bin/env bash
# Time to read a COLMAP database completely (cameras, images, keypoints,
# descriptors, matches, two-view geometries), as `deepaat database_info`
# reports it (wall and process CPU time; the wall time grows when other jobs
# keep the cores busy). Usage: scripts/bench_database_read.sh [DATABASE] [RUNS]
# Default: ../shared/data/odm_test_data/database.db (57 images), 5 runs.
# Needs a build (scripts/build.sh); BUILD_DIR overrides ./build.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
database=${1:-$root/../shared/data/odm_test_data/database.db}
runs=${2:-5}
deepaat=${BUILD_DIR:-$root/build}/mapper/cli/deepaat
[ -x "$deepaat" ] || { echo "bench_database_read: $deepaat not built (run scripts/build.sh)" >&2; exit 1; }
[ -f "$database" ] || { echo "bench_database_read: $database not found" >&2; exit 1; }

"$deepaat" database_info --database_path "$database" | grep -v '^read time'
# Each run prints "read time: WALL s (cpu CPU s)".
for _ in $(seq "$runs"); do
  "$deepaat" database_info --database_path "$database" |
    sed -n 's/^read time: \([0-9.]*\) s (cpu \([0-9.]*\) s)$/\1 \2/p'
done | awk -v runs="$runs" '
  { wall[NR] = $1; cpu[NR] = $2 }
  function median(a, n,   i, j, t) {
    for (i = 2; i <= n; ++i) for (j = i; j > 1 && a[j - 1] > a[j]; --j) { t = a[j]; a[j] = a[j - 1]; a[j - 1] = t }
    return a[int((n + 1) / 2)]
  }
  END {
    if (NR != runs) { print "bench_database_read: could not parse the read time" > "/dev/stderr"; exit 1 }
    printf "read time over %d runs: median wall %.3f s, median cpu %.3f s\n", runs, median(wall, NR), median(cpu, NR)
  }'
