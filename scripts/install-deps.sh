#!/usr/bin/env bash
# Installs the Debian 12 packages ppc needs to build, test and run its demo.
# Idempotent: installs only what is missing. `--check` only reports (exit 1
# when something is missing). No downloads outside apt.
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config
  postgresql-15 postgresql-server-dev-15 postgresql-15-postgis-3 postgis
  postgresql-15-pgtap libtap-parser-sourcehandler-pgtap-perl postgresql-15-plproxy
  libcgal-dev libgmp-dev libmpfr-dev libboost-dev libgeos-dev
  googletest libgtest-dev
  clang libclang-rt-14-dev
  gdal-bin librsvg2-bin unzip python3 perl
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ "${#missing[@]}" -eq 0 ]; then
  [ "${1:-}" = "--quiet" ] || echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi
if [ "${1:-}" = "--check" ]; then
  echo "install-deps: missing: ${missing[*]}"
  exit 1
fi

SUDO=
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null; then SUDO=sudo; else
    echo "install-deps: need root to install: ${missing[*]}" >&2
    echo "  run: apt-get install -y ${missing[*]}" >&2
    exit 1
  fi
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
# Debian's postgresql package starts a cluster on 5432; ppc's tests never use it.
