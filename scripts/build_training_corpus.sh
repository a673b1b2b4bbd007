#!/usr/bin/env bash
# Builds the real training / validation corpus of the network from image
# folders: per block, downscaled images (EXIF kept), a COLMAP database made
# with ../shared/data/README.md's recipe and `colmap mapper`'s largest model as
# the reference, in the layout `deepaat train` reads:
#   CORPUS_DIR/BLOCK/{database.db, reference/, images/, logs/}
#   CORPUS_DIR/manifest.tsv   block role licence images registered points mean_error_px status
# A source that already is a block (database.db + reference/, and labels.txt
# when it has one) is linked, not
# recomputed. Finished blocks are skipped on a re-run; an interrupted block
# resumes from its last finished stage (CORPUS_DIR/BLOCK.partial). Blocks
# where `colmap mapper` fails or registers too few images are named and left
# out (status "excluded: ..." in the manifest). Every heavy command runs
# under `nice -n 19` (--nice). Exit status: 0 done, 1 bad input or a failed stage,
# 2 bad arguments.
set -euo pipefail
source "$(dirname "$0")/lib/workflow.sh"

USAGE="usage: scripts/build_training_corpus.sh [options] SOURCES CORPUS_DIR

SOURCES is a text file, one block per line ('#' comments):
  NAME ROLE LICENCE PATH
ROLE is train or val; PATH (relative paths: to the SOURCES file's folder) is a folder
of geotagged images (JPEG/TIFF, or a folder holding images/), or a finished block
(database.db + reference/), which is linked as it is.

Options:
  --max_size N             longest image side after downscaling (default 1600)
  --max_num_features N     SIFT features per image (default 2048, the shared sets' recipe)
  --num_threads N          threads of every COLMAP stage (default 2)
  --min_registered F       least fraction of a block's images the reference must
                           register (default 0.5); fewer: the block is left out
  --progress_every S       seconds between progress lines of a running stage (default 60)
  --nice N                 niceness of the image and COLMAP work (default 19: the
                           machine stays usable for others)
  -h, --help               this text"

max_size=1600
max_num_features=2048
num_threads=2
min_registered=0.5
progress_every=60
niceness=19
while [ $# -gt 0 ]; do
  case $1 in
    -h|--help) echo "$USAGE"; exit 0 ;;
    --max_size|--max_num_features|--num_threads|--min_registered|--progress_every|--nice)
      [ $# -ge 2 ] || usage_error "$1 needs a value"
      case $1 in
        --max_size) max_size=$2 ;;
        --max_num_features) max_num_features=$2 ;;
        --num_threads) num_threads=$2 ;;
        --min_registered) min_registered=$2 ;;
        --progress_every) progress_every=$2 ;;
        --nice) niceness=$2 ;;
      esac
      shift 2 ;;
    -*) usage_error "unknown option $1" ;;
    *) break ;;
  esac
done
[ $# -eq 2 ] || usage_error "SOURCES and CORPUS_DIR are required"
sources=$1 corpus=$2
for n in "$max_size" "$max_num_features" "$num_threads" "$progress_every"; do
  [[ $n =~ ^[1-9][0-9]*$ ]] || usage_error "expected a positive integer, got '$n'"
done
[[ $niceness =~ ^[0-9]+$ ]] && [ "$niceness" -le 19 ] || usage_error "--nice expects 0-19, got '$niceness'"
[[ $min_registered =~ ^(0(\.[0-9]+)?|1(\.0*)?)$ ]] ||
  usage_error "--min_registered expects a fraction in [0, 1], got '$min_registered'"
[ -f "$sources" ] || die "SOURCES file $sources does not exist"
require_colmap
command -v exiftool > /dev/null 2>&1 || die "exiftool not found (scripts/install_deps.sh installs it)"
command -v convert > /dev/null 2>&1 || die "ImageMagick's convert not found (scripts/install_deps.sh installs it)"

IMAGE_PATTERN='.*\.\(jpe?g\|JPE?G\|tiff?\|TIFF?\)'
list_images() { find "$1" -maxdepth 1 -type f -regex "$IMAGE_PATTERN" | sort; }
is_block() { [ -f "$1/database.db" ] && [ -d "$1/reference" ]; }
# Images without EXIF GPS latitude in folder $1.
count_without_gps() {
  exiftool -q -q -m -T -GPSLatitude -ext jpg -ext jpeg -ext tif -ext tiff "$1" | grep -c '^-$' || true
}

# --- Read and check every source before any work: bad input fails in one line.
sources_dir=$(cd "$(dirname "$sources")" && pwd)
names=() roles=() licences=() paths=() image_dirs=() num_images=()
line_number=0
while IFS= read -r line || [ -n "$line" ]; do
  line_number=$((line_number + 1))
  line=${line%%#*}
  read -r name role licence path extra <<< "$line" || true
  [ -n "${name:-}" ] || continue
  where="$sources:$line_number"
  [ -n "${path:-}" ] && [ -z "${extra:-}" ] || die "$where: expected 'NAME ROLE LICENCE PATH'"
  [[ $name =~ ^[A-Za-z0-9_.-]+$ ]] || die "$where: block name '$name' must be letters, digits, '_', '-', '.'"
  [[ $role == train || $role == val ]] || die "$where: role must be train or val, got '$role'"
  for other in "${names[@]}"; do [ "$other" != "$name" ] || die "$where: block $name named twice"; done
  [[ $path == /* ]] || path=$sources_dir/$path
  [ -d "$path" ] || die "block $name: folder $path does not exist"
  path=$(cd "$path" && pwd)
  image_dir=$path
  if ! is_block "$path"; then
    [ -d "$path/images" ] && image_dir=$path/images
    count=$(list_images "$image_dir" | wc -l)
    [ "$count" -gt 0 ] || die "block $name: no images (JPEG/TIFF) in $image_dir"
    without_gps=$(count_without_gps "$image_dir")
    [ "$without_gps" -lt "$count" ] || die "block $name: no image in $image_dir has EXIF GPS; a block without GPS cannot serve"
    [ "$without_gps" -eq 0 ] || echo "note: block $name: $without_gps of $count images have no EXIF GPS (no prior for them)"
  else
    count=$(database_num_images "$path/database.db")
    [[ $count =~ ^[0-9]+$ ]] || die "block $name: cannot read $path/database.db"
  fi
  names+=("$name") roles+=("$role") licences+=("$licence") paths+=("$path")
  image_dirs+=("$image_dir") num_images+=("$count")
done < "$sources"
[ ${#names[@]} -gt 0 ] || die "SOURCES file $sources lists no block"

mkdir -p "$corpus"
corpus=$(cd "$corpus" && pwd)

# run_heavy LABEL LOG PROGRESS_REGEX CMD... : CMD under nice -n $niceness with its
# output in LOG; every $progress_every s the last LOG line matching
# PROGRESS_REGEX is shown. On failure: the end of the log, COLMAP's exit code.
# (A failing mapper only leaves its block out: the caller says so.)
run_heavy() {
  local label=$1 log=$2 regex=$3
  shift 3
  local start pid rc=0 waited=0
  start=$(now_s)
  echo "  $label (log: $log)"
  nice -n "$niceness" "$@" > "$log" 2>&1 &
  pid=$!
  while kill -0 "$pid" 2> /dev/null; do
    sleep 1
    waited=$((waited + 1))
    if [ $((waited % progress_every)) -eq 0 ]; then
      echo "    ... $(elapsed_s "$start") s: $(grep -a -E "$regex" "$log" | tail -n 1 | tr -s ' =' ' ' || true)"
    fi
  done
  wait "$pid" || rc=$?
  if [ $rc -ne 0 ]; then
    echo "    $label failed (exit $rc); last lines of $log:" >&2
    tail -n 5 "$log" | sed 's/^/      /' >&2
    return $rc
  fi
  echo "    done in $(elapsed_s "$start") s"
}

# Stage markers in the partial block: a stage whose marker exists is not run again.
stage_done() { [ -e "$1/logs/$2.done" ]; }
mark_done() { touch "$1/logs/$2.done"; }

downscale_images() {  # SRC_DIR DST_DIR: longest side <= max_size, EXIF and the file name kept
  local src=$1 dst=$2 file out num_done=0 total last_report=$SECONDS
  total=$(list_images "$src" | wc -l)
  mkdir -p "$dst"
  while IFS= read -r file; do
    num_done=$((num_done + 1))
    if [ $((SECONDS - last_report)) -ge "$progress_every" ]; then
      echo "    ... $num_done/$total images"
      last_report=$SECONDS
    fi
    out=$dst/$(basename "$file")
    [ -s "$out" ] && continue
    # -resize keeps EXIF (GPS, focal length); '>' never enlarges a smaller image.
    nice -n "$niceness" convert "$file" -resize "${max_size}x${max_size}>" -quality 95 "$out.tmp.${file##*.}" ||
      { echo "error: convert failed on $file" >&2; return 1; }
    mv "$out.tmp.${file##*.}" "$out"
  done < <(list_images "$src")
}

# build_block NAME IMAGE_DIR : the stages of one block in CORPUS_DIR/NAME.partial,
# renamed to CORPUS_DIR/NAME when the reference is in place. Returns 3 (after
# writing NAME.partial/excluded.txt) if the block is left out, 1 if a stage
# failed. (Called in an `||` list, where `set -e` is off: every failure returns
# explicitly.)
build_block() {
  local name=$1 source_images=$2
  local work=$corpus/$name.partial
  mkdir -p "$work/logs"
  local logs=$work/logs database=$work/database.db
  if ! stage_done "$work" images; then
    echo "  [1/5] downscale to ${max_size} px, EXIF kept -> $work/images"
    downscale_images "$source_images" "$work/images" || return 1
    local lost
    lost=$(count_without_gps "$work/images")
    [ "$lost" -le "$(count_without_gps "$source_images")" ] ||
      die "block $name: downscaling lost the EXIF GPS of $lost images"
    mark_done "$work" images
  fi
  if ! stage_done "$work" feature_extractor; then
    run_heavy "[2/5] colmap feature_extractor" "$logs/feature_extractor.log" 'Processed file' \
      colmap feature_extractor --database_path "$database" --image_path "$work/images" \
      --SiftExtraction.use_gpu 0 --SiftExtraction.num_threads "$num_threads" \
      --SiftExtraction.max_image_size 1000 --SiftExtraction.max_num_features "$max_num_features" ||
      { echo "error: block $name: colmap feature_extractor failed" >&2; return 1; }
    mark_done "$work" feature_extractor
  fi
  if ! stage_done "$work" spatial_matcher; then
    run_heavy "[3/5] colmap spatial_matcher" "$logs/spatial_matcher.log" 'Matching image' \
      colmap spatial_matcher --database_path "$database" \
      --SiftMatching.use_gpu 0 --SiftMatching.num_threads "$num_threads" \
      --SpatialMatching.max_num_neighbors 30 --SpatialMatching.max_distance 300 ||
      { echo "error: block $name: colmap spatial_matcher failed" >&2; return 1; }
    mark_done "$work" spatial_matcher
  fi
  if ! stage_done "$work" mapper; then
    rm -rf "$work/sparse" && mkdir -p "$work/sparse"
    if ! run_heavy "[4/5] colmap mapper" "$logs/mapper.log" 'Registering image' \
        colmap mapper --database_path "$database" --image_path "$work/images" \
        --output_path "$work/sparse" --Mapper.num_threads "$num_threads"; then
      echo "excluded: colmap mapper failed (see logs/mapper.log)" > "$work/excluded.txt"
      mark_done "$work" mapper
      return 3
    fi
    mark_done "$work" mapper
  fi
  [ ! -e "$work/excluded.txt" ] || return 3
  echo "  [5/5] the largest model -> reference/"
  local model best="" best_registered=0 registered total
  while IFS= read -r model; do
    read -r registered _ < <(model_stats "$model") || continue
    if [ "$registered" -gt "$best_registered" ]; then best=$model best_registered=$registered; fi
  done < <(model_dirs "$work/sparse")
  total=$(database_num_images "$database")
  if [ -z "$best" ]; then
    echo "excluded: colmap mapper made no model" > "$work/excluded.txt"
    return 3
  fi
  if awk -v r="$best_registered" -v n="$total" -v f="$min_registered" 'BEGIN { exit !(r < f * n) }'; then
    echo "excluded: colmap mapper registered only $best_registered of $total images" > "$work/excluded.txt"
    return 3
  fi
  rm -rf "$work/reference"
  mv "$best" "$work/reference"
  rm -rf "$work/sparse"
  rm -f "$work"/logs/*.done
  mv "$work" "$corpus/$name"
}

# The manifest over all blocks of SOURCES, rewritten (whole, then moved in)
# after every block, so an interrupted run leaves one for what it finished.
manifest=$corpus/manifest.tsv
write_manifest() {
  local i name block registered points error images status
  {
    printf 'block\trole\tlicence\timages\tregistered\tpoints\tmean_error_px\tstatus\n'
    for i in "${!names[@]}"; do
      name=${names[$i]} block=$corpus/${names[$i]}
      if is_block "$block"; then
        read -r registered points _ _ error < <(model_stats "$block/reference") ||
          die "colmap model_analyzer cannot read $block/reference"
        images=$(database_num_images "$block/database.db")
        status=ok
      else
        images=${num_images[$i]} registered=- points=- error=-
        status=$(cat "$block.partial/excluded.txt" 2> /dev/null || echo "not built")
      fi
      printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$name" "${roles[$i]}" "${licences[$i]}" \
        "$images" "$registered" "$points" "$error" "$status"
    done
  } > "$manifest.tmp"
  mv "$manifest.tmp" "$manifest"
}

# --- Build: blocks to link first (no work), then the smallest first.
order=$(for i in "${!names[@]}"; do
  if is_block "${paths[$i]}"; then echo "0 $i"; else echo "${num_images[$i]} $i"; fi
done | sort -n -k1,1 -k2,2 | cut -d' ' -f2)
start_all=$(now_s)
k=0
for i in $order; do
  k=$((k + 1))
  name=${names[$i]}
  block=$corpus/$name
  echo "[block $k/${#names[@]}] $name (${roles[$i]}, ${num_images[$i]} images): ${paths[$i]}"
  if is_block "${paths[$i]}"; then
    if [ ! -e "$block" ]; then
      mkdir -p "$block.partial"
      ln -sfn "${paths[$i]}/database.db" "$block.partial/database.db"
      ln -sfn "${paths[$i]}/reference" "$block.partial/reference"
      [ -d "${paths[$i]}/images" ] && ln -sfn "${paths[$i]}/images" "$block.partial/images"
      # A simulated or rendered block's exact labels (a rendered reference has no points).
      [ -f "${paths[$i]}/labels.txt" ] && ln -sfn "${paths[$i]}/labels.txt" "$block.partial/labels.txt"
      mv "$block.partial" "$block"
    fi
    echo "  linked (an existing block is reused, not recomputed)"
  elif is_block "$block"; then
    echo "  finished earlier: skipped"
  else
    rc=0
    build_block "$name" "${image_dirs[$i]}" || rc=$?
    [ $rc -eq 0 ] || [ $rc -eq 3 ] || exit $rc
    [ $rc -eq 0 ] || echo "  block $name left out: $(cut -d' ' -f2- "$block.partial/excluded.txt")"
  fi
  write_manifest
done

echo "manifest: $manifest"
cat "$manifest"
echo "build_training_corpus: done in $(elapsed_s "$start_all") s"
