#!/usr/bin/env bash
# Wall time and peak memory of `deepaat simulate` (issue 3 target: 5,000 images
# in < 2 min and < 4 GB). Usage: scripts/bench_simulate.sh [NUM_IMAGES] [SEED]
# Default 5000 images, seed 1, defaults for everything else. Writes into a
# temporary folder that is removed afterwards (~3-4 GB for 5,000 images).
# Needs a build (scripts/build.sh); BUILD_DIR overrides ./build, TMPDIR the scratch place.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
num_images=${1:-5000}
seed=${2:-1}
deepaat=${BUILD_DIR:-$root/build}/mapper/cli/deepaat
[ -x "$deepaat" ] || { echo "bench_simulate: $deepaat not built (run scripts/build.sh)" >&2; exit 1; }
[ -x /usr/bin/time ] || { echo "bench_simulate: /usr/bin/time missing (apt-get install time)" >&2; exit 1; }
scratch=$(mktemp -d "${TMPDIR:-/tmp}/bench_simulate.XXXXXX")
trap 'rm -rf "$scratch"' EXIT

echo "machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
/usr/bin/time -v "$deepaat" simulate --output_path "$scratch/survey" --num_images "$num_images" \
  --seed "$seed" 2> "$scratch/time.txt" | sed 's/^/  /'
wall=$(sed -n 's/.*Elapsed (wall clock) time (h:mm:ss or m:ss): //p' "$scratch/time.txt")
rss_kb=$(sed -n 's/.*Maximum resident set size (kbytes): //p' "$scratch/time.txt")
user=$(sed -n 's/.*User time (seconds): //p' "$scratch/time.txt")
system=$(sed -n 's/.*System time (seconds): //p' "$scratch/time.txt")
cpu=$(sed -n 's/.*Percent of CPU this job got: //p' "$scratch/time.txt")
db_bytes=$(stat -c %s "$scratch/survey/database.db")
echo "simulate $num_images images: wall $wall, peak memory $((rss_kb / 1024)) MiB," \
  "database $((db_bytes / 1024 / 1024)) MiB, CPU user $user s + system $system s ($cpu of a core;" \
  "a loaded machine stretches the wall time, not the CPU time)"
echo "machine after: load average $(cut -d' ' -f1-3 /proc/loadavg)"
