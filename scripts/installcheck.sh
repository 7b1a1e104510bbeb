#!/usr/bin/env bash
# `make installcheck`: the SQL test suites against the installed extension
# in a running cluster, as PGXS extensions do:
#   1. the generator's own checks of the fixture towns (test/gen/check_town.sql,
#      and test/gen/check_messy.sql of the messy one)
#   2. the README's getting-started, verbatim, on an empty database
#      (test/readme_example.sh)
#   3. pg_regress (test/sql/*.sql against expected/*.out)
#   4. pgTAP (test/pgtap/*.sql with pg_prove)
# libpq's environment (PGHOST, PGPORT, PGUSER) names the cluster; the role
# must be a superuser (the tests create roles and read /proc). It (re)creates
# the databases ${PPC_TEST_DB:-ppc_installcheck} (the fixtures: towns made
# by build/ppc_gentown, so run `make` first), _regress and _tap, and leaves
# them for inspection. Ends with "N passed, N failed".
#
# PostgreSQL 15's pg_regress reads DIR/sql and DIR/expected from one
# --inputdir: the directory is assembled in build/regress from test/sql and
# expected/ (results and regression.diffs are written there too).
set -uo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
db=${PPC_TEST_DB:-ppc_installcheck}
pg_config=${PG_CONFIG:-pg_config}
passed=0
failed=0
add() { passed=$((passed + $1)); failed=$((failed + $2)); echo "== $3: $1 passed, $2 failed"; }
finish() { echo; echo "$passed passed, $failed failed"; [ "$failed" -eq 0 ]; exit $?; }
[ -x build/ppc_gentown ] || { echo "installcheck: build/ppc_gentown is missing: run make first" >&2; add 0 1 setup; finish; }
if ! psql -qXAt -c "SELECT 1" >/dev/null; then
  echo "installcheck: cannot connect (set PGHOST, PGPORT, PGUSER)" >&2; add 0 1 setup; finish
fi
export PGOPTIONS="-c client_min_messages=warning"
for d in "$db" "${db}_regress" "${db}_tap"; do psql -qX -c "DROP DATABASE IF EXISTS \"$d\"" >/dev/null; done
if ! { psql -qX -v ON_ERROR_STOP=1 -c "CREATE DATABASE \"$db\"" &&
       psql -qX -v ON_ERROR_STOP=1 -d "$db" -c "CREATE EXTENSION postgis; CREATE EXTENSION pgtap; CREATE EXTENSION ppc;" &&
       test/fixtures.sh "$db"; } >/dev/null; then
  add 0 1 fixtures; finish
fi
unset PGOPTIONS
echo "installcheck: ppc $(psql -qXAt -d "$db" -c "SELECT extversion FROM pg_extension WHERE extname = 'ppc'") in database $db"

echo "== generated town check"
if psql -qX -v ON_ERROR_STOP=1 -v prefix=town -v schema=public -d "$db" -f test/gen/check_town.sql >build/check_town.log 2>&1; then
  add 1 0 "check_town"
else
  cat build/check_town.log; add 0 1 "check_town"
fi
if psql -qX -v ON_ERROR_STOP=1 -v prefix=messy -v schema=public -d "$db" -f test/gen/check_messy.sql >build/check_messy.log 2>&1; then
  add 1 0 "check_messy"
else
  cat build/check_messy.log; add 0 1 "check_messy"
fi

echo "== README getting-started"
rme=$(test/readme_example.sh 2>&1)
echo "$rme"
if echo "$rme" | grep -q '^ok '; then add 1 0 "readme"; else add 0 1 "readme"; fi

echo "== pg_regress"
PG_REGRESS=$(dirname "$("$pg_config" --pgxs)")/../test/regress/pg_regress
rdir=build/regress
rm -rf "$rdir" && mkdir -p "$rdir/sql" "$rdir/expected"
cp test/sql/*.sql "$rdir/sql/"
cp expected/*.out "$rdir/expected/" 2>/dev/null || true
tests=$(ls test/sql/*.sql | xargs -n1 basename | sed 's/\.sql$//' | sort)
psql -qX -c "CREATE DATABASE \"${db}_regress\" TEMPLATE \"$db\"" >/dev/null
[ "$(id -u)" -eq 0 ] && chmod -R a+rwX "$rdir"
rout=$("$PG_REGRESS" --inputdir="$rdir" --outputdir="$rdir" --use-existing --dbname="${db}_regress" $tests 2>&1)
rrc=$?
echo "$rout" | grep -E '\.\.\.' || echo "$rout"
rp=$(echo "$rout" | grep -cE '\.\.\. ok' || true)
rf=$(echo "$rout" | grep -cE '\.\.\. (FAILED|failed)' || true)
if [ "$rrc" -ne 0 ] && [ "$rf" -eq 0 ]; then rf=1; fi
if [ -s "$rdir/regression.diffs" ]; then echo "---- $rdir/regression.diffs"; cat "$rdir/regression.diffs"; fi
add "$rp" "$rf" "pg_regress"

echo "== pgTAP"
psql -qX -c "CREATE DATABASE \"${db}_tap\" TEMPLATE \"$db\"" >/dev/null
tout=$(pg_prove -d "${db}_tap" test/pgtap/*.sql 2>&1)
trc=$?
echo "$tout" | tail -n 25
tt=$(echo "$tout" | grep -oE 'Tests=[0-9]+' | grep -oE '[0-9]+' || echo 0)
tf=$(echo "$tout" | grep -oE 'Failed: [0-9]+\)' | grep -oE '[0-9]+' | awk '{s+=$1} END {print s+0}')
tf=${tf:-0}
if [ "$trc" -ne 0 ] && [ "$tf" -eq 0 ]; then tf=1; fi
add $(( ${tt:-0} - tf < 0 ? 0 : ${tt:-0} - tf )) "$tf" "pgTAP"
finish
