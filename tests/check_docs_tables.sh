#!/usr/bin/env bash
# The docs' generated tables hold what their programs write (scripts/docs-tables.py): each
# program of a block runs in full into a folder of this test's own, then the blocks are compared
# with the tables, timing columns apart.
# Usage: check_docs_tables.sh BUILD_FOLDER [--only NAME | --except NAME]: every block, the block
# NAME alone, or every block but NAME (so that two tests can share the blocks and run side by
# side).
set -euo pipefail
build=${1:?build folder}
mode=${2:-}
chosen=${3:-}
case "$mode" in
  ""|--only|--except) ;;
  *) echo "check_docs_tables: unknown option '$mode' (--only NAME or --except NAME)"; exit 2 ;;
esac
here=$(cd "$(dirname "$0")/.." && pwd)
results=$(mktemp -d)
trap 'rm -rf "$results"' EXIT
names=()
while read -r name page; do
  if [ "$mode" = --only ] && [ "$name" != "$chosen" ]; then continue; fi
  if [ "$mode" = --except ] && [ "$name" = "$chosen" ]; then continue; fi
  [ -x "$build/$name" ] || { echo "docs_tables: no program $build/$name for the block in $page"; exit 1; }
  (cd "$here" && "$build/$name" --out "$results/$name" > "$results/$name.log" 2>&1) ||
    { echo "docs_tables: $name failed:"; tail -5 "$results/$name.log"; exit 1; }
  names+=("$name")
done < <("$here/scripts/docs-tables.py" list)
[ ${#names[@]} -gt 0 ] || { echo "docs_tables: no block named '$chosen'"; exit 1; }
"$here/scripts/docs-tables.py" check "$results" "${names[@]}"
