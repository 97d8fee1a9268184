#!/usr/bin/env bash
# The tests read no wall clock: a test bounds how long something takes by CPU time, and waits
# for a program until it reaches a point or ends (docs/development.md, When a test fails), so
# that a loaded machine cannot fail it. Names each line that reads one and exits 1.
# Usage: check_no_wall_time.sh [FILE...]   (default: the Catch2 and pytest sources of tests/)
set -u
here=$(cd "$(dirname "$0")" && pwd)
if [ "$#" -eq 0 ]; then
  set -- "$here"/test_*.cpp "$here"/*.hpp "$here"/python/*.py
fi
pattern='steady_clock|system_clock|high_resolution_clock|gettimeofday|CLOCK_MONOTONIC|CLOCK_REALTIME|time\.monotonic|time\.time\(|perf_counter'
if found=$(grep -nE "$pattern" "$@"); then
  echo "$found"
  echo "check_no_wall_time: the lines above read a wall clock: bound CPU time instead"
  exit 1
fi
echo "check_no_wall_time: $# files, none reads a wall clock"
