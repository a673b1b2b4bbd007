#!/usr/bin/env bash
# The bundled sample, tests/data/rendered_sample: 12 rendered 1000x750 survey
# photos with drone EXIF and their exact truth, made by `deepaat simulate`.
# Regenerates it byte for byte (tests/sim: BundledSample) into OUTPUT
# (default: the sample itself; its README.md is kept).
set -euo pipefail
source "$(dirname "$0")/lib/workflow.sh"
USAGE="usage: scripts/make_sample.sh [OUTPUT]"
[ "${1:-}" = "-h" ] || [ "${1:-}" = "--help" ] && { echo "$USAGE"; exit 0; }
[ $# -le 1 ] || usage_error "one OUTPUT at most"
out=${1:-$WORKFLOW_ROOT/tests/data/rendered_sample}
deepaat=$(find_deepaat)
# Also in docs/simulator.md and the sample's README.md.
SAMPLE_FLAGS=(--num_images 12 --seed 19 --num_threads 2 --write_plot 0
  --Flight.num_strips 3
  --Camera.width 1000 --Camera.height 750 --Camera.focal_length_px 850
  --Camera.principal_point_std_px 2.5
  --Render.images 1 --Render.jpeg_quality 80 --Render.make DeepAAT --Render.model SimCam)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$deepaat" simulate --output_path "$tmp/sample" "${SAMPLE_FLAGS[@]}" > "$tmp/simulate.log" ||
  { cat "$tmp/simulate.log" >&2; die "deepaat simulate failed"; }
mkdir -p "$out"
rm -rf "$out/images" "$out/reference" "$out/gps.txt" "$out/exif_gps.txt" "$out/gps_outliers.txt" \
  "$out/simulation.json"
cp -r "$tmp/sample/." "$out/"
echo "make_sample: wrote $out ($(du -sh "$out" | cut -f1))"
