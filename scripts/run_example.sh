#!/usr/bin/env bash
# The README's main job: the bundled sample (12 rendered survey photos with
# drone EXIF and their exact truth, tests/data/rendered_sample, made by
# scripts/make_sample.sh) from images to a georeferenced COLMAP model with
# scripts/reconstruct.sh, after installing the Debian packages and building;
# then the model's error against the truth.
set -euo pipefail
source "$(dirname "$0")/lib/workflow.sh"

USAGE="usage: scripts/run_example.sh [--skip_setup] [WORKSPACE]

Installs the Debian packages (scripts/install_deps.sh), builds build/ (scripts/build.sh),
then runs scripts/reconstruct.sh on tests/data/rendered_sample/images into WORKSPACE
(default build/example/rendered_sample; an earlier example workspace there is replaced),
prints the summary and the model's camera centre and rotation errors against the
sample's true poses (deepaat evaluate).
  --skip_setup   use the existing build/ (no package install, no build)
  -h, --help     this text"

setup=1 workspace=$WORKFLOW_ROOT/build/example/rendered_sample
sample=$WORKFLOW_ROOT/tests/data/rendered_sample
while [ $# -gt 0 ]; do
  case $1 in
    -h|--help) echo "$USAGE"; exit 0 ;;
    --skip_setup) setup=0; shift ;;
    -*) usage_error "unknown option $1" ;;
    *) [ $# -eq 1 ] || usage_error "one WORKSPACE at most"; workspace=$1; shift ;;
  esac
done

if [ $setup -eq 1 ]; then
  echo "== set-up: Debian packages and build (scripts/install_deps.sh, scripts/build.sh)"
  "$WORKFLOW_ROOT/scripts/install_deps.sh"
  "$WORKFLOW_ROOT/scripts/build.sh" "$WORKFLOW_ROOT/build"
fi
export DEEPAAT_BIN=${DEEPAAT_BIN:-$WORKFLOW_ROOT/build/mapper/cli/deepaat}

echo "== images -> COLMAP model: scripts/reconstruct.sh on the bundled sample"
if [ -e "$workspace" ]; then  # replace only an earlier example workspace
  [ -f "$workspace/database.db" ] && [ -f "$workspace/logs/feature_extractor.log" ] ||
    die "$workspace exists and is not an earlier example workspace: choose another WORKSPACE"
  rm -rf "$workspace"
fi
# 1000 x 750 photos; 2048 features keep the example quick.
"$WORKFLOW_ROOT/scripts/reconstruct.sh" --max_num_features 2048 "$sample/images" "$workspace"

echo "== deepaat mapper timing and summary ($workspace/logs/deepaat_mapper.log)"
sed -n '/^Timing:/,$p' "$workspace/logs/deepaat_mapper.log"
echo "== the model: $workspace/sparse/0 (COLMAP binary, local ENU metres; origin in origin.txt:" \
     "$(cat "$workspace/sparse/0/origin.txt"))"
echo "   view it: colmap gui --database_path $workspace/database.db" \
     "--image_path $sample/images --import_path $workspace/sparse/0"
echo "== against the truth: deepaat evaluate (sim3 onto the true ENU poses of $sample/reference)"
"$DEEPAAT_BIN" evaluate --model_path "$workspace/sparse/0" --reference_path "$sample/reference" \
  --align 1 | grep -v '^ *$'
