#!/usr/bin/env bash
# Installs the Debian packages the suite builds against, and only those that are missing.
# Idempotent: when everything is present it prints one line and touches nothing.
set -euo pipefail

packages=(
  cmake g++ make ninja-build pkg-config
  libeigen3-dev libsundials-dev libfmt-dev catch2 libbenchmark-dev
  nlohmann-json3-dev libcli11-dev gnuplot-nox libopenmpi-dev openmpi-bin
)

missing=()
for package in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$package")
  fi
done

if [ "${#missing[@]}" -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

exec "$(dirname "$0")/apt-install.sh" install-deps "${missing[@]}"
