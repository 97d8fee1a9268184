#!/usr/bin/env bash
# Installs what `make bench-peer` needs beyond the build: Debian's NumPy/SciPy for /usr/bin/python3
# (a python3 earlier on PATH, e.g. pyenv, does not see them; the peer is run with /usr/bin/python3).
# Idempotent: when SciPy imports it prints one line and touches nothing.
set -euo pipefail

if /usr/bin/python3 -c 'import numpy, scipy' >/dev/null 2>&1; then
  echo "install-peer-deps: python3-scipy present ($(/usr/bin/python3 -c 'import scipy; print(scipy.__version__)'))"
  exit 0
fi

exec "$(dirname "$0")/apt-install.sh" install-peer-deps python3-scipy python3-numpy
