#!/usr/bin/env bash
# Install every Debian package dexphase needs (listed in scripts/debian-packages.txt).
#
# Idempotent and quiet: when all packages are present it prints nothing and touches
# nothing; otherwise it runs `apt-get update` once and installs only what is missing,
# non-interactively. Run as root (or with sudo available).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
list="$here/debian-packages.txt"

# the list without comments and blank lines
mapfile -t packages < <(sed -e 's/#.*//' -e 's/[[:space:]]//g' "$list" | grep -v '^$')

# what dpkg does not report as installed (one dpkg-query call for the whole list)
mapfile -t installed < <(dpkg-query -W -f='${Package} ${Status}\n' "${packages[@]}" 2>/dev/null \
                           | awk '$2 == "install" && $3 == "ok" && $4 == "installed" { print $1 }' || true)
missing=()
for pkg in "${packages[@]}"; do
  found=0
  for have in "${installed[@]}"; do
    if [[ "$have" == "$pkg" ]]; then found=1; break; fi
  done
  if [[ $found -eq 0 ]]; then missing+=("$pkg"); fi
done
if [[ ${#missing[@]} -eq 0 ]]; then
  exit 0
fi

# root runs apt-get itself; anyone else needs sudo
as_root=()
if [[ "$(id -u)" -ne 0 ]]; then
  if ! command -v sudo >/dev/null 2>&1; then
    echo "setup.sh: missing packages: ${missing[*]}; run as root to install them" >&2
    exit 1
  fi
  as_root=(sudo)
fi

echo "setup.sh: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -qq
"${as_root[@]}" env DEBIAN_FRONTEND=noninteractive \
  apt-get install -y -qq -o Dpkg::Options::=--force-confdef -o Dpkg::Options::=--force-confold \
  "${missing[@]}" </dev/null
