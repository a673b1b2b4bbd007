# Helpers of the bash-driven workflow tests. Sourced by each test with
#   test.sh DEEPAAT_BINARY WORK_DIR
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: $0 DEEPAAT_BINARY WORK_DIR" >&2; exit 2; }
export DEEPAAT_BIN=$1
WORK_DIR=$2
SOURCE_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
SAMPLE_DIR=$SOURCE_DIR/tests/data/rendered_sample
SAMPLE_IMAGES=$SAMPLE_DIR/images
# The shared sample workspace: made by workflow_reconstruct_sample (a CTest
# fixture), read by the batch and benchmark tests.
SAMPLE_WORKSPACE=$WORK_DIR/sample_workspace
source "$SOURCE_DIR/scripts/lib/workflow.sh"

num_failures=0
fail() {
  echo "FAIL: $*" >&2
  num_failures=$((num_failures + 1))
}
check() {  # check DESCRIPTION CMD...: CMD must succeed
  local what=$1
  shift
  if "$@"; then echo "ok: $what"; else fail "$what"; fi
}
# expect_exit CODE LOG CMD...: runs CMD (output to LOG), checks its exit code.
expect_exit() {
  local want=$1 log=$2 rc=0
  shift 2
  "$@" > "$log" 2>&1 || rc=$?
  if [ $rc -eq "$want" ]; then
    echo "ok: exit $rc: $*"
  else
    fail "exit $rc (wanted $want): $*"
    tail -n 20 "$log" >&2
  fi
}
contains() { grep -q -- "$2" "$1"; }
not_contains() { ! grep -q -- "$2" "$1"; }
json_true() { jq -e "$2" "$1" > /dev/null; }  # json_true FILE EXPR
# Floating-point comparison: less_equal A B
less_equal() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a + 0 <= b + 0) }'; }

finish() {
  if [ $num_failures -gt 0 ]; then
    echo "$num_failures check(s) failed" >&2
    exit 1
  fi
  echo "all checks passed"
}
