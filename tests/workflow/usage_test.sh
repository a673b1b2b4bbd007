#!/usr/bin/env bash
# Bad arguments give a usage error (exit 2, the usage line on stderr), bad
# inputs a one-line error (exit 1), -h the options (exit 0); nothing is run.
source "$(dirname "$0")/test_lib.sh"
scripts=$SOURCE_DIR/scripts
rm -rf "$WORK_DIR/usage"  # a failed earlier run may have left its workspace
mkdir -p "$WORK_DIR/usage"
log=$WORK_DIR/usage/out.log
for script in reconstruct.sh batch.sh bench_vs_colmap.sh run_example.sh; do
  expect_exit 0 "$log" "$scripts/$script" -h
  check "$script -h prints the usage" contains "$log" "usage: scripts/$script"
  expect_exit 2 "$log" "$scripts/$script" --no_such_option
  check "$script names the unknown option" contains "$log" "unknown option --no_such_option"
done
for script in reconstruct.sh batch.sh bench_vs_colmap.sh; do
  expect_exit 2 "$log" "$scripts/$script"
  check "$script without arguments prints the usage" contains "$log" "usage: scripts/$script"
done
expect_exit 2 "$log" "$scripts/reconstruct.sh" --max_image_size big "$SAMPLE_IMAGES" "$WORK_DIR/usage/ws"
check "reconstruct.sh rejects a non-number" contains "$log" "expected a positive number"
expect_exit 2 "$log" "$scripts/reconstruct.sh" --max_image_size
check "reconstruct.sh asks for the missing value" contains "$log" "needs a value"
expect_exit 1 "$log" "$scripts/reconstruct.sh" "$SAMPLE_IMAGES" "$WORK_DIR/usage/ws" --DeepAAT.no_such_flag 1
check "bad deepaat mapper flags are caught before any work" contains "$log" "no_such_flag"
expect_exit 1 "$log" "$scripts/reconstruct.sh" "$SAMPLE_IMAGES" "$WORK_DIR/usage/ws" --DeepAAT.weights_path "$WORK_DIR/usage/none.pt"
check "a missing weights file is caught before any work" contains "$log" "none.pt"
expect_exit 2 "$log" "$scripts/batch.sh" "$WORK_DIR/usage/x.db"
check "batch.sh requires --output_dir" contains "$log" "output_dir is required"
expect_exit 2 "$log" "$scripts/batch.sh" --output_dir "$WORK_DIR/usage/batch" --timeout soon x.db
expect_exit 2 "$log" "$scripts/bench_vs_colmap.sh" only_one_argument

expect_exit 1 "$log" "$scripts/reconstruct.sh" "$WORK_DIR/usage/no_images" "$WORK_DIR/usage/ws"
check "reconstruct.sh names the missing folder" contains "$log" "no_images does not exist"
mkdir -p "$WORK_DIR/usage/empty"
expect_exit 1 "$log" "$scripts/reconstruct.sh" "$WORK_DIR/usage/empty" "$WORK_DIR/usage/ws"
check "reconstruct.sh rejects an empty folder" contains "$log" "holds no files"
check "no workspace made for bad input" test ! -e "$WORK_DIR/usage/ws"
expect_exit 1 "$log" "$scripts/bench_vs_colmap.sh" "$WORK_DIR/usage/none.db" "$SAMPLE_IMAGES"
check "bench_vs_colmap.sh names the missing database" contains "$log" "none.db does not exist"
expect_exit 1 "$log" env DEEPAAT_BIN=/nonexistent/deepaat "$scripts/reconstruct.sh" "$SAMPLE_IMAGES" "$WORK_DIR/usage/ws"
check "a bad DEEPAAT_BIN is named" contains "$log" "DEEPAAT_BIN=/nonexistent/deepaat"
mkdir -p "$WORK_DIR/usage/precious" && touch "$WORK_DIR/usage/precious/keep"
expect_exit 1 "$log" "$scripts/run_example.sh" --skip_setup "$WORK_DIR/usage/precious"
check "run_example.sh never deletes a folder it did not make" test -f "$WORK_DIR/usage/precious/keep"
finish
