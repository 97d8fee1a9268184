#!/usr/bin/env bash
# After a CTest run that failed: keeps its logs and prints, once more and together, the output of
# each failing test, whatever kind it is (Catch2 case, script, Python test, program run), so that
# the end of `make test` names them. Usage: print_failed_tests.sh BUILD_FOLDER
# The logs are copied into BUILD_FOLDER/Testing/failed-<UTC time>/ (LastTest.log holds every
# test's command line and output, LastTestsFailed.log the failing tests), which the next CTest
# run does not overwrite.
set -u
build=${1:?build folder}
logs="$build/Testing/Temporary"
failed="$logs/LastTestsFailed.log"
if [ ! -s "$failed" ]; then
  echo "print_failed_tests: no failing test recorded in $failed"
  exit 0
fi
kept="$build/Testing/failed-$(date -u +%Y%m%dT%H%M%SZ)"
mkdir -p "$kept"
cp "$failed" "$logs/LastTest.log" "$kept/" 2>/dev/null
echo "==== $(grep -c . "$failed") failing test(s); logs kept in $kept"
# LastTestsFailed.log: "NUMBER:NAME" a line. LastTest.log: each test's record runs from the line
# "K/N Testing: NAME" to the line "\"NAME\" time elapsed: ..."; the last record of a name is
# printed (with --repeat a test has one record per run, the failing one last).
while IFS= read -r line; do
  name=${line#*:}
  echo "==== failed: $name"
  NAME=$name awk '
    BEGIN { name = ENVIRON["NAME"] }
    !inside && $0 ~ /^[0-9]+\/[0-9]+ Testing: / && substr($0, index($0, "Testing: ") + 9) == name {
      inside = 1
      record = ""
    }
    inside { record = record $0 "\n" }
    inside && index($0, "\"" name "\" time elapsed:") == 1 {
      inside = 0
      last = record
    }
    END { printf "%s", (inside ? record : last) }
  ' "$logs/LastTest.log"
done < "$failed"
echo "==== end of the failing tests' output"
