#!/usr/bin/env bash
# The torch-free configuration a user who only maps builds
# (-DDEEPAAT_WITH_TORCH=OFF, scripts/install_deps.sh --runtime): configures
# this source tree without libtorch, builds `deepaat` from the compiler cache
# (the same objects as this build), checks that nothing it links names
# libtorch, and maps the sample workspace with the network. Skips (77)
# without ccache: a second full compile is the CI's build, not a test's.
# The build goes next to this one (BUILD_notorch): ccache, keyed on paths
# relative to CCACHE_BASEDIR, hits only at the same depth.
source "$(dirname "$0")/test_lib.sh"
command -v ccache > /dev/null || { echo "skipped: no ccache (a cold second build)"; exit 77; }
main_build=$(cd "$(dirname "$DEEPAAT_BIN")/../.." && pwd)
build=${main_build}_notorch
export CCACHE_BASEDIR=$SOURCE_DIR
expect_exit 0 "$WORK_DIR/notorch_cmake.log" \
  cmake -S "$SOURCE_DIR" -B "$build" -DCMAKE_BUILD_TYPE=Release -DDEEPAAT_WITH_TORCH=OFF
expect_exit 0 "$WORK_DIR/notorch_build.log" cmake --build "$build" -j "$(nproc)" --target deepaat
bin=$build/mapper/cli/deepaat
[ -x "$bin" ] || { fail "no deepaat in $build; see $WORK_DIR/notorch_build.log"; finish; }
check "the torch-free build has no libtorch module" test ! -e "$build/network/libdeepaat_torch.so"
ldd "$bin" > "$WORK_DIR/notorch_ldd.txt"
check "deepaat links no libtorch" not_contains "$WORK_DIR/notorch_ldd.txt" torch
out=$WORK_DIR/notorch_model
rm -rf "$out" && mkdir -p "$out"
expect_exit 0 "$WORK_DIR/notorch_mapper.log" "$bin" mapper \
  --database_path "$SAMPLE_WORKSPACE/database.db" --image_path "$SAMPLE_IMAGES" --output_path "$out"
check "the network initialised the poses" contains "$WORK_DIR/notorch_mapper.log" "network: width="
check "a model was written" test -s "$out/0/points3D.bin"
# train needs libtorch: a one-line error, not a crash.
expect_exit 1 "$WORK_DIR/notorch_train.log" "$bin" train --help
check "train names the missing libtorch" contains "$WORK_DIR/notorch_train.log" "this build has no libtorch"
finish
