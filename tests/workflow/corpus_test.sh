#!/usr/bin/env bash
# scripts/build_training_corpus.sh on the bundled sample (400 px, 512 SIFT
# features to stay fast): the block it writes is one `deepaat train` loads, the manifest
# holds model_analyzer's figures, a re-run skips the finished block, a block
# colmap mapper cannot reconstruct is named and left out, an existing block is
# linked, and bad input fails in one line before any work.
source "$(dirname "$0")/test_lib.sh"
# The geotagged photos the corpus is built from in this test (exit 77 = skip).
CORPUS_SAMPLE_IMAGES=${CORPUS_SAMPLE_IMAGES:-$SAMPLE_IMAGES}
build=$SOURCE_DIR/scripts/build_training_corpus.sh
work=$WORK_DIR/corpus
rm -rf "$work"
mkdir -p "$work"
log=$work/out.log

num_sample=$(find "$CORPUS_SAMPLE_IMAGES" -maxdepth 1 -type f | wc -l)
num_with_gps=$(exiftool -q -q -m -T -GPSLatitude "$CORPUS_SAMPLE_IMAGES" | grep -c -v '^-$' || true)
if [ "$num_sample" -eq 0 ] || [ "$num_with_gps" -lt "$num_sample" ]; then
  echo "SKIP: the sample $CORPUS_SAMPLE_IMAGES has $num_with_gps of $num_sample images with EXIF GPS"
  exit 77
fi

# --- Bad input: a one-line error, exit 1, no block made.
mkdir -p "$work/empty" "$work/no_gps"
for f in $(find "$CORPUS_SAMPLE_IMAGES" -maxdepth 1 -type f | sort | head -n 2); do
  exiftool -q -q -gps:all= -o "$work/no_gps/" "$f"
done
bad_input() {  # bad_input WHAT EXPECTED_MESSAGE SOURCES_LINE
  printf '%s\n' "$3" > "$work/bad_sources.txt"
  expect_exit 1 "$log" "$build" "$work/bad_sources.txt" "$work/bad_corpus"
  check "$1: named" contains "$log" "$2"
  check "$1: one line" test "$(wc -l < "$log")" -eq 1
  check "$1: no corpus written" test ! -e "$work/bad_corpus"
}
bad_input "missing folder" "does not exist" "a train MIT $work/no_such_folder"
bad_input "no images" "no images" "a train MIT $work/empty"
bad_input "no GPS" "has EXIF GPS" "a train MIT $work/no_gps"
bad_input "bad role" "role must be train or val" "a test MIT $CORPUS_SAMPLE_IMAGES"
bad_input "short line" "expected 'NAME ROLE LICENCE PATH'" "a train $CORPUS_SAMPLE_IMAGES"
expect_exit 0 "$log" "$build" -h
check "-h prints the usage" contains "$log" "usage: scripts/build_training_corpus.sh"
expect_exit 2 "$log" "$build" --no_such_option
check "an unknown option is named" contains "$log" "unknown option --no_such_option"
expect_exit 1 "$log" "$build" "$work/no_such_sources.txt" "$work/bad_corpus"
check "a missing SOURCES file is named" contains "$log" "no_such_sources.txt does not exist"
expect_exit 2 "$log" "$build" --max_size big "$work/bad_sources.txt" "$work/bad_corpus"
check "a bad number is a usage error" contains "$log" "expected a positive integer"

# --- A block from the sample, and one colmap mapper cannot reconstruct:
# noise images that carry the sample's GPS (features, but no verified match).
mkdir -p "$work/noise"
for f in $(find "$CORPUS_SAMPLE_IMAGES" -maxdepth 1 -type f | sort | head -n 4); do
  out=$work/noise/$(basename "$f")
  convert -seed 1 -size 400x225 xc:gray +noise Random "$out"
  exiftool -q -q -overwrite_original -TagsFromFile "$f" -gps:all -exif:FocalLength "$out"
done
images_before=$(cd "$CORPUS_SAMPLE_IMAGES" && sha256sum -- *)
cat > "$work/sources.txt" << EOF
# test corpus
sample train BSD-2-Clause $CORPUS_SAMPLE_IMAGES
noise  val   none         noise
EOF
corpus=$work/blocks
small=(--max_size 400 --max_num_features 512 --nice 0)  # nice 0: as the other tests
expect_exit 0 "$log" "$build" "${small[@]}" "$work/sources.txt" "$corpus"
cat "$log"
block=$corpus/sample
check "block has database.db" test -s "$block/database.db"
for file in cameras.bin images.bin points3D.bin; do
  check "reference has $file" test -s "$block/reference/$file"
done
check "no partial block left for the sample" test ! -e "$corpus/sample.partial"
check "the sample images are unchanged" test "$(cd "$CORPUS_SAMPLE_IMAGES" && sha256sum -- *)" = "$images_before"
first=$(ls "$block/images" | head -n 1)
read -r width height < <(identify -format '%w %h\n' "$block/images/$first")
read -r source_width source_height < <(identify -format '%w %h\n' "$CORPUS_SAMPLE_IMAGES/$first")
source_side=$(( source_width > source_height ? source_width : source_height ))
check "images downscaled to 400 px (${source_width}x${source_height} -> ${width}x${height})" \
  test "$(( width > height ? width : height ))" -eq "$(( source_side < 400 ? source_side : 400 ))"
check "downscaled images keep the EXIF GPS" \
  test "$(exiftool -q -q -T -GPSLatitude "$block/images" | grep -c -v '^-$')" -eq "$num_sample"
check "progress per block and stage" contains "$log" "\[block 2/2\] sample"
check "progress names the mapper stage" contains "$log" "\[4/5\] colmap mapper"

# The manifest row agrees with colmap model_analyzer on the reference.
manifest=$corpus/manifest.tsv
check "manifest header" contains "$manifest" "^block	role	licence	images	registered	points	mean_error_px	status$"
read -r _ role licence images registered points error status < <(grep '^sample	' "$manifest")
read -r model_registered model_points _ _ model_error < <(model_stats "$block/reference")
echo "manifest: role $role, licence $licence, $registered/$images registered, $points points, $error px, $status"
check "manifest role and licence" test "$role $licence" = "train BSD-2-Clause"
check "manifest images = database images" test "$images" = "$(database_num_images "$block/database.db")"
check "manifest figures = model_analyzer's" test "$registered $points $error" = "$model_registered $model_points $model_error"
check "at least 90 % of the $num_sample images registered" test "$(( 10 * ${registered:-0} ))" -ge "$(( 9 * num_sample ))"
check "at least 300 points" test "${points:-0}" -ge 300
check "status ok" test "$status" = ok
check "the noise block is named as left out" contains "$log" "block noise left out"
check "the noise block is excluded in the manifest" contains "$manifest" "^noise	val	none	4	-	-	-	excluded: "
check "no block folder for the noise block" test ! -e "$corpus/noise"

# deepaat reads the block: the database's GPS priors, and one training step.
expect_exit 0 "$log" "$DEEPAAT_BIN" database_info --database_path "$block/database.db"
check "database_info sees the GPS priors" grep -q -i "gps" "$log"
if "$DEEPAAT_BIN" train --help > "$log" 2>&1; then
  expect_exit 0 "$log" env OMP_WAIT_POLICY=PASSIVE "$DEEPAAT_BIN" train --train "$block" \
    --val "$block" --num_val_samples 1 --output_path "$work/weights.pt" --num_steps 1 \
    --min_images 10 --max_images 18 --val_every 1000 --num_threads 2
  grep -a -E '] (step|val step) 1 ' "$log" || true
  check "deepaat train wrote weights from the block" test -s "$work/weights.pt"
  check "deepaat train validated on the block (labels, targets from its reference)" \
    contains "$log" "] val step 1 loss [0-9]"
  check "no NaN in training" not_contains "$log" "nan"
else  # a -DDEEPAAT_WITH_TORCH=OFF build: no training step to take
  check "train names the missing libtorch" contains "$log" "this build has no libtorch"
fi

# --- A re-run skips finished blocks and does not recompute the excluded one;
# an existing block is linked, not rebuilt.
database_before=$(sha256sum < "$block/database.db")
printf 'again train BSD-2-Clause %s\n' "$block" >> "$work/sources.txt"
expect_exit 0 "$log" "$build" "${small[@]}" "$work/sources.txt" "$corpus"
check "re-run skips the finished block" contains "$log" "finished earlier: skipped"
check "re-run runs no stage" not_contains "$log" "(log: "
check "re-run leaves the database as it was" test "$(sha256sum < "$block/database.db")" = "$database_before"
check "an existing block is linked" test "$(readlink "$corpus/again/database.db")" = "$block/database.db"
check "the linked block is in the manifest" contains "$corpus/manifest.tsv" "^again	train	BSD-2-Clause	$images	$registered	$points	"
# A simulated / rendered block's labels.txt is linked with it (training reads it).
labelled=$work/labelled_source
mkdir -p "$labelled" && cp -r "$block/reference" "$labelled/" && ln -sfn "$block/database.db" "$labelled/database.db"
echo "1 0 1" > "$labelled/labels.txt"
printf 'labelled val simulated %s\n' "$labelled" >> "$work/sources.txt"
expect_exit 0 "$log" "$build" "${small[@]}" "$work/sources.txt" "$corpus"
check "a block's labels.txt is linked" test "$(readlink "$corpus/labelled/labels.txt")" = "$labelled/labels.txt"
check "a block without one gets none" test ! -e "$corpus/again/labels.txt"
finish
