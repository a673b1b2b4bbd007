#!/usr/bin/env bash
# The C++ sources keep the project's .clang-format (Google style, 100
# columns): fails listing each file clang-format would change. Skips (77)
# where clang-format is not installed (scripts/install_deps.sh installs it).
source "$(dirname "$0")/test_lib.sh"
command -v clang-format > /dev/null || { echo "skip: clang-format not installed"; exit 77; }
cd "$SOURCE_DIR"
unformatted=$WORK_DIR/format/unformatted.txt
mkdir -p "$(dirname "$unformatted")"
: > "$unformatted"
while IFS= read -r file; do
  clang-format --dry-run --Werror "$file" > /dev/null 2>&1 || echo "$file" >> "$unformatted"
done < <(find colmap_ext mapper network tests -name '*.cc' -o -name '*.h' | sort)
check "every C++ source as clang-format writes it" test ! -s "$unformatted"
[ ! -s "$unformatted" ] || { echo "run clang-format -i on:" >&2; cat "$unformatted" >&2; }
finish
