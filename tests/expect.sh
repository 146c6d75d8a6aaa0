#!/bin/sh
# Runs a command, shows its output, and passes only if it exits with the expected code AND its output
# (stdout and stderr together) matches the pattern (grep -E). ctest's PASS_REGULAR_EXPRESSION alone ignores
# the exit code, so a run that crashed after printing the expected line would pass.
#
#   expect.sh CODE PATTERN command [args...]      CODE: an exit code, or "nonzero"
code=$1
pattern=$2
shift 2
log=$(mktemp)
"$@" > "$log" 2>&1
rc=$?
cat "$log"
if ! grep -Eq -- "$pattern" "$log"; then
  echo "expect.sh: the output does not match: $pattern"
  rm -f "$log"
  exit 1
fi
rm -f "$log"
if [ "$code" = nonzero ]; then
  [ "$rc" -ne 0 ] && [ "$rc" -lt 128 ] && exit 0
  echo "expect.sh: exit code $rc, expected a clean non-zero exit"
  exit 1
fi
if [ "$rc" -ne "$code" ]; then
  echo "expect.sh: exit code $rc, expected $code"
  exit 1
fi
exit 0
