#!/usr/bin/env bash
# The held-out randomised surveys of the network's validation protocol
# (docs/network.md, "Held-out surveys"): one simulated and one rendered survey
# of each kind the randomiser draws -- camera heading turning with the drone
# (follow), held by the gimbal (held) or strip by strip either (mixed), each
# nadir and tilted -- from seeds no training or training-validation block uses
# (train_randomized.sh: 100001.., 110001.., 120001.., 200001..). Each survey's
# drawn kind is checked against the table below, so a change of the
# randomiser cannot silently change what the protocol measures. Writes
#   OUT_DIR/surveys/NAME/   the blocks (simulated: seconds; rendered: ~4 min)
#   OUT_DIR/blocks/         a corpus of role val (scripts/build_training_corpus.sh),
#                           which scripts/bench_validation.sh reads
# Finished surveys are kept on a re-run. Exit status: 0 done, 1 a failed
# stage or a survey of the wrong kind, 2 bad arguments.
set -euo pipefail
source "$(dirname "$0")/lib/workflow.sh"
source "$(dirname "$0")/lib/randomized_blocks.sh"

USAGE="usage: scripts/build_validation_surveys.sh [options] OUT_DIR [DEEPAAT_BINARY]

Options:
  --only NAME[,NAME...]  these surveys of the table only (default all twelve)
  --num_images N         images of every survey (default: simulated ones draw 100-250,
                         rendered ones have 80); a test's small surveys
  -h, --help             this text"

# NAME SEED KIND [SIMULATE_FLAG...]: sim_* are simulated, rendered_* rendered.
SURVEYS=(
  "sim_follow_300003 300003 follow"
  "sim_held_300002 300002 held"
  "sim_mixed_300001 300001 mixed"
  "sim_follow_tilted_310002 310002 follow_tilted --Sim.oblique_probability 1"
  "sim_held_tilted_310001 310001 held_tilted --Sim.oblique_probability 1"
  "sim_mixed_tilted_310007 310007 mixed_tilted --Sim.oblique_probability 1"
  "rendered_follow_320001 320001 follow"
  "rendered_held_320005 320005 held"
  "rendered_mixed_320009 320009 mixed"
  "rendered_follow_tilted_330001 330001 follow_tilted --Sim.oblique_probability 1"
  "rendered_held_tilted_330007 330007 held_tilted --Sim.oblique_probability 1"
  "rendered_mixed_tilted_330005 330005 mixed_tilted --Sim.oblique_probability 1"
)

only="" num_images=""
while [ $# -gt 0 ]; do
  case $1 in
    -h|--help) echo "$USAGE"; exit 0 ;;
    --only|--num_images)
      [ $# -ge 2 ] || usage_error "$1 needs a value"
      if [ "$1" = --only ]; then only=$2; else num_images=$2; fi
      shift 2 ;;
    -*) usage_error "unknown option $1" ;;
    *) break ;;
  esac
done
[ $# -ge 1 ] && [ $# -le 2 ] || usage_error "OUT_DIR is required"
out=$1
deepaat=${2:-$(find_deepaat)}
[ -x "$deepaat" ] || die "$deepaat is not an executable"
[ -z "$num_images" ] || [[ $num_images =~ ^[1-9][0-9]*$ ]] ||
  usage_error "--num_images expects a positive integer, got '$num_images'"
names=()
for survey in "${SURVEYS[@]}"; do names+=("${survey%% *}"); done
selected=("${names[@]}")
if [ -n "$only" ]; then
  IFS=, read -r -a selected <<< "$only"
  for name in "${selected[@]}"; do
    [[ " ${names[*]} " == *" $name "* ]] || usage_error "--only: no survey '$name' (${names[*]})"
  done
fi
mkdir -p "$out/surveys"
out=$(cd "$out" && pwd)

sources=$out/sources.txt
: > "$sources.tmp"
for survey in "${SURVEYS[@]}"; do
  read -r name seed kind flags <<< "$survey"
  [[ " ${selected[*]} " == *" $name "* ]] || continue
  dir=$out/surveys/$name
  read -r -a extra <<< "${flags:-}"
  if [[ $name == sim_* ]]; then
    sizes=(--Sim.min_images 100 --Sim.max_images 250)
    [ -z "$num_images" ] || sizes=(--num_images "$num_images")
    simulate_randomized "$deepaat" "$dir" "$seed" "${sizes[@]}" "${extra[@]}"
  else
    echo "render $name (seed $seed)"
    render_randomized "$deepaat" "$dir" "$seed" "${num_images:-80}" "${extra[@]}"
  fi
  drawn=$(randomized_kind "$dir")
  [ "$drawn" = "$kind" ] ||
    die "$name: seed $seed drew a $drawn survey, not $kind (the randomiser changed: pick another seed)"
  echo "$name val simulated surveys/$name" >> "$sources.tmp"
done
mv "$sources.tmp" "$sources"
"$WORKFLOW_ROOT/scripts/build_training_corpus.sh" "$sources" "$out/blocks"
echo "build_validation_surveys: $out/blocks (scripts/bench_validation.sh --weights W $out/blocks WORK_DIR)"
