#!/usr/bin/env bash
# The layer check refuses a model source that includes a study header, and a header outside
# every layer's folder, and names each.
set -u
repository=$(mktemp -d)
trap 'rm -rf "$repository"' EXIT
mkdir -p "$repository/core/src/model" "$repository/core/src/studies" \
         "$repository/core/include/ctol/studies" "$repository/core/include/ctol/model"
printf '#include "ctol/studies/envelope_study.hpp"\n' > "$repository/core/src/model/trim.cpp"
printf '#include "ctol/foundation/errors.hpp"\n' > "$repository/core/src/studies/envelope_study.cpp"
touch "$repository/core/include/ctol/studies/envelope_study.hpp" \
      "$repository/core/include/ctol/model/trim.hpp" "$repository/core/include/ctol/loose.hpp"
checker="$(dirname "$0")/../scripts/check-layers.py"
if output=$("$checker" "$repository"); then
  echo "the check passed a model source that includes a study header"; exit 1
fi
grep -qF "core/src/model/trim.cpp (model) includes a header of studies" <<< "$output" ||
  { echo "the include is not named: $output"; exit 1; }
grep -qF "core/include/ctol/loose.hpp: outside every layer's folder" <<< "$output" ||
  { echo "the loose header is not named: $output"; exit 1; }
echo "the check refuses the include and the loose header: ok"
