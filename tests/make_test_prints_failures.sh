#!/usr/bin/env bash
# `make test` on a build whose tests fail ends with each failing test's output, keeps CTest's logs
# and fails with CTest's status; a passing test's output is not repeated. The build is a small
# CMake project made here, its tests named as Catch2 names its cases (spaces, commas, brackets).
# Usage: make_test_prints_failures.sh CMAKE
set -u
cmake=${1:?cmake}
here=$(cd "$(dirname "$0")/.." && pwd)
project=$(mktemp -d)
trap 'rm -rf "$project"' EXIT
cat > "$project/CMakeLists.txt" << 'EOF'
cmake_minimum_required(VERSION 3.20)
project(failing_tests NONE)
enable_testing()
add_test(NAME "passes, quietly" COMMAND sh -c "echo output-of-the-passing-test")
add_test(NAME "fails: a case (with, commas) [tag]"
         COMMAND sh -c "echo output-of-the-failing-test; echo its-error >&2; exit 3")
add_test(NAME "fails: a case" COMMAND sh -c "echo output-of-the-other-failing-test; exit 1")
EOF
"$cmake" -S "$project" -B "$project/build" > /dev/null || { echo "cannot configure $project"; exit 1; }
# Outside the make that runs CTest: no jobserver of its own to inherit.
output=$(env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make -C "$here" --no-print-directory test \
           BUILD="$project/build" JOBS=2 2>&1)
status=$?
failed=0
expect() { grep -qF -- "$1" <<< "$summary" || { echo "missing from the summary: $1"; failed=1; }; }
[ "$status" -ne 0 ] || { echo "make test passed a build whose tests fail"; failed=1; }
summary=${output#*==== }  # what follows the CTest run
expect "2 failing test(s); logs kept in $project/build/Testing/failed-"
expect "==== failed: fails: a case (with, commas) [tag]"
expect "output-of-the-failing-test"
expect "its-error"
expect "==== failed: fails: a case"
expect "output-of-the-other-failing-test"
if grep -qF "output-of-the-passing-test" <<< "$summary"; then
  echo "the passing test's output is in the summary"; failed=1
fi
ls "$project"/build/Testing/failed-*/LastTest.log > /dev/null 2>&1 ||
  { echo "no copy of LastTest.log kept"; failed=1; }
if [ "$failed" -ne 0 ]; then
  echo "---- make test said:"; echo "$output"; exit 1
fi
echo "make test names each failing test with its output, and keeps the logs: ok"
