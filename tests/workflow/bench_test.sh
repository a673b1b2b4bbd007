#!/usr/bin/env bash
# scripts/bench_vs_colmap.sh on the sample database: both mappers run on
# copies, the table and bench.json hold every figure, the input is unchanged.
source "$(dirname "$0")/test_lib.sh"
out=$WORK_DIR/bench_out
rm -rf "$out"
database=$SAMPLE_WORKSPACE/database.db
checksum_before=$(sha256sum < "$database")
expect_exit 0 "$WORK_DIR/bench.log" "$SOURCE_DIR/scripts/bench_vs_colmap.sh" --output_dir "$out" \
  --name sample --num_threads 2 "$database" "$SAMPLE_IMAGES"
cat "$WORK_DIR/bench.log"
json=$out/bench.json
check "input database unchanged" test "$(sha256sum < "$database")" = "$checksum_before"
check "each mapper had its own copy" test -s "$out/colmap/database.db" -a -s "$out/deepaat/database.db"
for key in colmap.seconds colmap.cpu_seconds colmap.peak_memory_mb colmap.registered colmap.points \
           deepaat.seconds deepaat.cpu_seconds deepaat.peak_memory_mb deepaat.registered deepaat.points \
           deepaat.mean_reprojection_error_px speed_ratio agreement.position_error_m.median \
           agreement.rotation_error_deg.median; do
  check "bench.json has $key > 0" json_true "$json" ".$key > 0"
done
check "speed ratio is colmap/deepaat time" json_true "$json" \
  '((.colmap.seconds / .deepaat.seconds) - .speed_ratio | fabs) < 0.06'
check "deepaat registers at least as many images as colmap" json_true "$json" \
  '.deepaat.registered >= .colmap.registered'
check "deepaat's figures are model_analyzer's" test \
  "$(model_stats "$out/deepaat/sparse/0" | cut -d' ' -f1,2)" = "$(jq -r '"\(.deepaat.registered) \(.deepaat.points)"' "$json")"
check "the table has both columns" contains "$WORK_DIR/bench.log" "| colmap mapper | deepaat mapper |"
check "the table has the agreement" contains "$WORK_DIR/bench.log" "common images: camera centres"
finish
