#!/usr/bin/env bash
# Loads the generated test fixtures into database $1 (libpq env vars give
# the server): towns made by build/ppc_gentown, deterministic from a seed.
# Nothing here reads ../shared: a fresh clone can run the whole suite.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
db=${1:?usage: fixtures.sh DATABASE}
gen=$top/build/ppc_gentown
"$gen" --parcels 2000 --seed 7 --prefix town | psql -qX -v ON_ERROR_STOP=1 -d "$db" >/dev/null
"$gen" --parcels 300 --seed 11 --prefix small | psql -qX -v ON_ERROR_STOP=1 -d "$db" >/dev/null
# as messy as a real cadastre (a river and margin without parcels, gaps,
# slivers, an island), in an odd SRID: ETRS89-LAEA (3035)
"$gen" --parcels 1500 --seed 4 --messy --srid 3035 --origin-x 3950000 --origin-y 3250000 --prefix messy |
  psql -qX -v ON_ERROR_STOP=1 -d "$db" >/dev/null
echo "fixtures: town (2000 parcels, seed 7), small (300 parcels, seed 11), messy (1500 parcels, seed 4, --messy, SRID 3035)"
