#!/usr/bin/env bash
# The docs' generated tables hold what their programs write (scripts/docs-tables.py): each
# program of a block runs in full into a folder of this test's own, then the blocks are compared
# with the tables, timing columns apart. Usage: check_docs_tables.sh BUILD_FOLDER
set -euo pipefail
build=${1:?build folder}
here=$(cd "$(dirname "$0")/.." && pwd)
results=$(mktemp -d)
trap 'rm -rf "$results"' EXIT
while read -r name page; do
  [ -x "$build/$name" ] || { echo "docs_tables: no program $build/$name for the block in $page"; exit 1; }
  (cd "$here" && "$build/$name" --out "$results/$name" > "$results/$name.log" 2>&1) ||
    { echo "docs_tables: $name failed:"; tail -5 "$results/$name.log"; exit 1; }
done < <("$here/scripts/docs-tables.py" list)
"$here/scripts/docs-tables.py" check "$results"
