#!/usr/bin/env bash
# scripts/batch.sh over a set with a broken database, a missing input and a
# name clash: the broken jobs are reported, the others complete, the summary
# lists them all and the exit status is non-zero.
source "$(dirname "$0")/test_lib.sh"
set_dir=$WORK_DIR/batch_inputs out=$WORK_DIR/batch_out
rm -rf "$set_dir" "$out"
mkdir -p "$set_dir/survey_b"
database=$SAMPLE_WORKSPACE/database.db
cp "$database" "$set_dir/survey_a.db"                # a database file
cp "$database" "$set_dir/survey_b/database.db"       # a workspace folder
ln -s "$SAMPLE_IMAGES" "$set_dir/survey_b/images"    #   with its images
echo "not a database" > "$set_dir/broken.db"
checksum_before=$(sha256sum "$set_dir/survey_a.db" "$set_dir/survey_b/database.db")
printf '# inputs\n%s\n%s/missing.db\n' "$set_dir/survey_b" "$set_dir" > "$set_dir/list.txt"

expect_exit 1 "$WORK_DIR/batch.log" "$SOURCE_DIR/scripts/batch.sh" --output_dir "$out" \
  "$set_dir/survey_a.db" "$set_dir/broken.db" --list "$set_dir/list.txt" "$set_dir/survey_a.db" \
  -- --Mapper.num_threads 2
cat "$WORK_DIR/batch.log"
csv=$out/summary.csv json=$out/summary.json
check "summary.csv has a header and 5 jobs" test "$(wc -l < "$csv")" -eq 6
check "summary.json has 5 jobs" test "$(jq length "$json")" -eq 5
status() { jq -r --arg n "$1" '.[] | select(.name == $n) | .status' "$json"; }
check "broken database failed" test "$(status broken)" = failed
check "its message names the file" test -n "$(jq -r '.[] | select(.name == "broken") | .message | select(test("broken.db"))' "$json")"
check "missing input failed" test "$(status missing)" = failed
check "database file job ok" test "$(status survey_a)" = ok
check "workspace job ok" test "$(status survey_b)" = ok
check "repeated input gets its own name" test "$(status survey_a_2)" = ok
check "the CSV row of the broken job says failed" grep -q '^"broken",.*,failed,' "$csv"

# Figures of a good job match colmap model_analyzer on the model it wrote.
read -r registered points _ _ reprojection < <(model_stats "$out/survey_a/sparse/0") ||
  fail "no model for survey_a"
# (The error compared as a number: jq drops trailing zeros, 0.393180 -> 0.39318.)
check "survey_a figures are model_analyzer's" json_true "$json" \
  ".[] | select(.name == \"survey_a\") | .images == 12 and .registered == $registered and
   .points == $points and ((.mean_reprojection_px - $reprojection) | fabs) < 1e-6"
check "survey_b read its images for colours" not_contains "$out/survey_b/log.txt" "colours skipped"
check "survey_a had no images to read" contains "$out/survey_a/log.txt" "colours skipped"
check "inputs unchanged" test "$(sha256sum "$set_dir/survey_a.db" "$set_dir/survey_b/database.db")" = "$checksum_before"
check "no side files beside the inputs" test -z "$(ls "$set_dir" | grep -E -- '-(wal|shm)$')"

# A second run into the same folder refuses to overwrite the job folders.
expect_exit 1 "$WORK_DIR/batch_again.log" "$SOURCE_DIR/scripts/batch.sh" --output_dir "$out" "$set_dir/survey_a.db"
check "existing job output is reported" contains "$WORK_DIR/batch_again.log" "exists"
finish
