# Sourced by the shell suites (tests/test_*.sh): a scratch folder removed on exit, counted
# failures, checks of a command's exit code and stderr, and the suite's last line.
#   source "$(dirname "$0")/support/lib.sh"
#   ... fail "what went wrong" ...; expect 1 "needle" cmd args...
#   finish NAME
# A suite that must stop something on exit defines on_exit(); it runs before the folder goes.
tmp=$(mktemp -d)
failures=0
lib_exit() {
  if declare -F on_exit >/dev/null; then on_exit; fi
  rm -rf "$tmp"
}
trap lib_exit EXIT

fail() {
  echo "FAIL: $*"
  failures=$((failures + 1))
}

# expect CODE NEEDLE CMD...: CMD exits CODE and says NEEDLE on stderr (kept in $tmp/err.txt).
expect() {
  local code=$1 needle=$2
  shift 2
  "$@" >"$tmp/out.txt" 2>"$tmp/err.txt"
  local rc=$?
  [ "$rc" -eq "$code" ] || fail "$* exited $rc, not $code: $(cat "$tmp/err.txt")"
  grep -qF -- "$needle" "$tmp/err.txt" || fail "$*: stderr lacks '$needle': $(cat "$tmp/err.txt")"
}

# field KEY FILE: the number after "KEY": in a JSON line (the first match; null kept).
field() {
  perl -ne 'if (/"\Q'"$1"'\E":(-?[0-9.eE+-]+|null)/) { print "$1\n"; exit }' "$2"
}

# check_num CONDITION: succeeds when awk evaluates CONDITION true, e.g. check_num "$x > 1e-3".
check_num() {
  awk "BEGIN { exit !($1) }"
}

# finish NAME: the suite's last line, and its exit code.
finish() {
  if [ "$failures" -ne 0 ]; then
    echo "$1: $failures check(s) failed"
    exit 1
  fi
  echo "$1: all passed"
}
