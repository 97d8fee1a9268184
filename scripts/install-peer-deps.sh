#!/usr/bin/env bash
# Installs what `make bench-peer` needs beyond the build: Debian's NumPy/SciPy for /usr/bin/python3
# (a python3 earlier on PATH, e.g. pyenv, does not see them; the peer is run with /usr/bin/python3).
# Idempotent: when SciPy imports it prints one line and touches nothing.
set -euo pipefail

if /usr/bin/python3 -c 'import numpy, scipy' >/dev/null 2>&1; then
  echo "install-peer-deps: python3-scipy present ($(/usr/bin/python3 -c 'import scipy; print(scipy.__version__)'))"
  exit 0
fi

if [ "$(id -u)" -eq 0 ]; then
  as_root=()
elif command -v sudo >/dev/null 2>&1; then
  as_root=(sudo)
else
  echo "install-peer-deps: python3-scipy missing, and not root and no sudo: install it by hand" >&2
  exit 1
fi

echo "install-peer-deps: installing python3-scipy"
export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" apt-get update -qq
"${as_root[@]}" apt-get install -y -qq --no-install-recommends python3-scipy python3-numpy
echo "install-peer-deps: done"
