#!/usr/bin/env bash
# Installs the built extension into the PostgreSQL that PG_CONFIG names
# (default: pg_config on the PATH). Its directories are the system's: as
# root it installs directly, otherwise with sudo when there is one.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
pg_config=${PG_CONFIG:-pg_config}
SUDO=
if [ "$(id -u)" -ne 0 ]; then
  if [ -w "$("$pg_config" --pkglibdir)" ] && [ -w "$("$pg_config" --sharedir)/extension" ]; then
    SUDO=
  elif command -v sudo >/dev/null; then
    SUDO=sudo
  else
    echo "install: $("$pg_config" --pkglibdir) is not writable and there is no sudo: run as root" >&2
    exit 1
  fi
fi
$SUDO cmake --install "$top/build" >/dev/null
echo "installed ppc into $("$pg_config" --pkglibdir) and $("$pg_config" --sharedir)/extension"
