#!/bin/sh
# Every GoogleTest suite of a test binary is registered with ctest: a suite added to the binary but not to
# tests/CMakeLists.txt would never run.   check_suites.sh BINARY SUITE...
bin=$1
shift
have=$("$bin" --gtest_list_tests | sed -n 's/^\([A-Za-z0-9_]*\)\.$/\1/p' | sort | tr '\n' ' ')
want=$(printf '%s\n' "$@" | sort | tr '\n' ' ')
echo "$bin: suites $have"
if [ -z "$have" ] || [ "$have" != "$want" ]; then
  echo "check_suites.sh: registered in tests/CMakeLists.txt: $want"
  exit 1
fi
