#!/usr/bin/env bash
# Library code logs through glog (colmap_ext/util/logging.h): only the
# commands' entry points (mapper/cli/, network/*_command.cc, network/tools/)
# print to stdout or stderr. Fails listing each direct print elsewhere:
# printf/puts, std::cout/cerr/clog, or any use of stdout/stderr (fprintf,
# fputs, fflush to them). snprintf and fprintf to a file are fine.
source "$(dirname "$0")/test_lib.sh"
cd "$SOURCE_DIR"
print='(^|[^[:alnum:]_])(std::)?(printf|vprintf|puts|putchar|perror)[[:space:]]*\(|std::(cout|cerr|clog)([^[:alnum:]_]|$)|(^|[^[:alnum:]_])(stdout|stderr)([^[:alnum:]_]|$)'
prints() { sed 's|//.*||' "$1" | grep -nE "$print" | sed "s|^|$1:|"; }

# The pattern itself: it catches prints, not their look-alikes.
mkdir -p "$WORK_DIR/library_logging"
sample=$WORK_DIR/library_logging/sample.cc
printf '%s\n' 'std::printf("a\n");' '  printf("b");' 'std::cout << 1;' 'std::cerr << 2;' \
  'std::fprintf(stderr, "c");' 'std::fflush(stdout);' 'puts("d");' > "$sample"
check "the pattern finds all 7 prints of a sample" test "$(prints "$sample" | wc -l)" -eq 7
printf '%s\n' 'std::snprintf(line, sizeof(line), "x");' 'std::fprintf(file, "%u\n", id);' \
  'options.RotationInputs();' 'LOG(INFO) << line;  // not std::cout' > "$sample"
check "and none of formatting, files, look-alikes, comments" test -z "$(prints "$sample")"

offenders=$WORK_DIR/library_logging/offenders.txt
: > "$offenders"
while IFS= read -r file; do
  case $file in
    network/tools/* | *_command.cc | colmap_ext/util/logging.cc) continue ;;  # entry points; the sink
  esac
  prints "$file" >> "$offenders" || true
done < <(find colmap_ext mapper/scene mapper/sfm mapper/pipeline mapper/io mapper/sim network \
           -name '*.cc' -o -name '*.h' | sort)
check "library code logs through glog, printing nothing itself" test ! -s "$offenders"
[ ! -s "$offenders" ] || { echo "direct prints in library code (use LOG(INFO/WARNING/ERROR)):" >&2; cat "$offenders" >&2; }
finish
