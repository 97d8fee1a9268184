#!/usr/bin/env bash
# Replaces the block between "<!-- BEGIN generated: NAME -->" and "<!-- END generated: NAME -->"
# in README.md with the contents of FILE, so a study's table in the README is what its last run
# wrote. Usage: scripts/update-readme-table.sh NAME FILE
set -euo pipefail
name=${1:?name} file=${2:?file}
readme="$(dirname "$0")/../README.md"
[ -f "$file" ] || { echo "update-readme-table: no $file (run the study first)" >&2; exit 1; }
grep -q "<!-- BEGIN generated: $name -->" "$readme" ||
  { echo "update-readme-table: README.md has no block '$name'" >&2; exit 1; }
tmp=$(mktemp "$readme.XXXXXX")
awk -v name="$name" -v file="$file" '
  $0 == "<!-- BEGIN generated: " name " -->" { print; while ((getline line < file) > 0) print line; skip = 1; next }
  $0 == "<!-- END generated: " name " -->" { skip = 0 }
  !skip { print }' "$readme" > "$tmp"
mv "$tmp" "$readme"
echo "update-readme-table: README.md block '$name' now holds $file"
