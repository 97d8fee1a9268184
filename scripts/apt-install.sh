#!/usr/bin/env bash
# Installs Debian packages with apt-get, as root or through sudo; the one place the installers
# (install-deps.sh, install-peer-deps.sh) ask for root. Usage: apt-install.sh WHO PACKAGE...
set -euo pipefail
who=$1
shift
if [ "$(id -u)" -eq 0 ]; then
  as_root=()
elif command -v sudo >/dev/null 2>&1; then
  as_root=(sudo)
else
  echo "$who: missing $*, and not root and no sudo: install them by hand" >&2
  exit 1
fi
echo "$who: installing $*"
export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" apt-get update -qq
"${as_root[@]}" apt-get install -y -qq --no-install-recommends "$@"
echo "$who: done"
