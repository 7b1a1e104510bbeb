#!/usr/bin/env bash
# The whole test suite (`make test`):
#   1. unit tests of src/core (GoogleTest, built with ASan + UBSan)
#   2. pg_regress (test/sql/*.sql against expected/*.out)
#   3. pgTAP (test/pgtap/*.sql with pg_prove)
#   4. reliability (test/reliability: memory flatness over 1,000 calls,
#      cancel / statement_timeout latency and atomicity on a large town,
#      two sessions building, dropping and looking up one map name)
#   5. fuzzing (scripts/fuzz.sh, PPC_FUZZ_SECONDS per target, default 30)
# 2 and 3 run against a throwaway cluster (scripts/pgtmp.sh) created in a
# temporary directory and removed afterwards. Ends with "N passed, N failed".
set -uo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
passed=0
failed=0
add() { passed=$((passed + $1)); failed=$((failed + $2)); echo "== $3: $1 passed, $2 failed"; }
finish() {
  echo
  echo "$passed passed, $failed failed"
  [ "$failed" -eq 0 ]
  exit $?
}

echo "== build"
if ! scripts/build.sh --asan; then add 0 1 build; finish; fi
if ! scripts/install.sh; then add 0 1 install; finish; fi

# ---- 1. unit tests ----
echo "== unit tests (ASan/UBSan)"
out=$(ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1 build-asan/ppc_unit_tests 2>&1)
rc=$?
echo "$out" | grep -E '^\[( +OK| +FAILED|  PASSED|==========)' | grep -vE '^\[ +OK' || true
up=$(echo "$out" | grep -oE '^\[  PASSED  \] [0-9]+' | grep -oE '[0-9]+$' || echo 0)
uf=$(echo "$out" | grep -oE '^\[  FAILED  \] [0-9]+ tests?, listed' | grep -oE '[0-9]+' || echo 0)
if [ "$rc" -ne 0 ] && [ "${uf:-0}" -eq 0 ]; then echo "$out" | tail -30; uf=1; fi
add "${up:-0}" "${uf:-0}" "unit"

# ---- the throwaway cluster ----
tmp=$(mktemp -d /tmp/ppc-test.XXXXXX)
trap 'scripts/pgtmp.sh stop "$tmp"' EXIT
if ! env=$(scripts/pgtmp.sh start "$tmp"); then cat "$tmp"/*.log 2>/dev/null; add 0 1 cluster; finish; fi
# shellcheck disable=SC1090
. "$env"
export PGOPTIONS="-c client_min_messages=warning"
psql -qX -v ON_ERROR_STOP=1 -c "CREATE DATABASE ppc_fixture" >/dev/null
psql -qX -v ON_ERROR_STOP=1 -d ppc_fixture -c "CREATE EXTENSION postgis; CREATE EXTENSION pgtap; CREATE EXTENSION ppc;" >/dev/null
if ! test/fixtures.sh ppc_fixture; then add 0 1 fixtures; finish; fi
unset PGOPTIONS

# ---- the generator's own check of the fixture town (planar partition, LKI node property, ...) ----
echo "== generated town check"
if psql -qX -v ON_ERROR_STOP=1 -v prefix=town -v schema=public -d ppc_fixture -f test/gen/check_town.sql >"$tmp/check_town.log" 2>&1; then
  add 1 0 "check_town"
else
  cat "$tmp/check_town.log"; add 0 1 "check_town"
fi

# ---- 2. pg_regress ----
echo "== pg_regress"
PG_REGRESS=$(dirname "$(pg_config --pgxs)")/../test/regress/pg_regress
rdir=build/regress
rm -rf "$rdir" && mkdir -p "$rdir/sql" "$rdir/expected"
# PostgreSQL 15's pg_regress reads DIR/sql and DIR/expected from one
# --inputdir: we assemble that directory from test/sql and expected/.
cp test/sql/*.sql "$rdir/sql/"
cp expected/*.out "$rdir/expected/" 2>/dev/null || true
tests=$(ls test/sql/*.sql | xargs -n1 basename | sed 's/\.sql$//' | sort)
psql -qX -c "CREATE DATABASE ppc_regress TEMPLATE ppc_fixture" >/dev/null
[ "$(id -u)" -eq 0 ] && chmod -R a+rwX "$rdir"
rout=$("$PG_REGRESS" --inputdir="$rdir" --outputdir="$rdir" --host="$PGHOST" --port="$PGPORT" --user="$PGUSER" \
  --use-existing --dbname=ppc_regress $tests 2>&1)
rrc=$?
echo "$rout" | grep -E '^(test|ok|not ok| +[a-z_0-9]+ +\.\.\.)|\.\.\.' || echo "$rout"
rp=$(echo "$rout" | grep -cE '\.\.\. ok' || true)
rf=$(echo "$rout" | grep -cE '\.\.\. (FAILED|failed)' || true)
if [ "$rrc" -ne 0 ] && [ "$rf" -eq 0 ]; then rf=1; fi
if [ -s "$rdir/regression.diffs" ]; then echo "---- regression.diffs"; cat "$rdir/regression.diffs"; fi
add "$rp" "$rf" "pg_regress"

# ---- 3. pgTAP ----
echo "== pgTAP"
psql -qX -c "CREATE DATABASE ppc_tap TEMPLATE ppc_fixture" >/dev/null
tout=$(pg_prove -d ppc_tap test/pgtap/*.sql 2>&1)
trc=$?
echo "$tout" | tail -n 25
tt=$(echo "$tout" | grep -oE 'Tests=[0-9]+' | grep -oE '[0-9]+' || echo 0)
tf=$(echo "$tout" | grep -oE 'Failed: [0-9]+\)' | grep -oE '[0-9]+' | awk '{s+=$1} END {print s+0}')
tf=${tf:-0}
if [ "$trc" -ne 0 ] && [ "$tf" -eq 0 ]; then tf=1; fi
add $(( ${tt:-0} - tf < 0 ? 0 : ${tt:-0} - tf )) "$tf" "pgTAP"

# ---- 4. reliability: memory flatness, cancel latency and atomicity ----
# (test/reliability/*.sh print "ok ..." / "not ok ..." lines)
reliability() { # label script args...
  local label=$1 out rc
  shift
  echo "== $label"
  out=$("$@" 2>&1)
  rc=$?
  echo "$out" | grep -vE '^(NOTICE|CONTEXT|PL/pgSQL| )'
  local p f
  p=$(echo "$out" | grep -cE '^ok' || true)
  f=$(echo "$out" | grep -cE '^not ok' || true)
  if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then f=1; fi
  add "$p" "$f" "$label"
}
psql -qX -c "CREATE DATABASE ppc_rel TEMPLATE ppc_fixture" >/dev/null
reliability "memory (1,000 calls)" test/reliability/memory.sh ppc_rel
reliability "cancel and statement_timeout" test/reliability/cancel.sh ppc_rel
reliability "two sessions on one map name" test/reliability/concurrent.sh ppc_rel

# ---- 5. fuzzing (libFuzzer, bounded time) ----
echo "== fuzz (${PPC_FUZZ_SECONDS:-30} s per target)"
fout=$(scripts/fuzz.sh "${PPC_FUZZ_SECONDS:-30}" 2>&1)
frc=$?
echo "$fout" | grep -E '^fuzz ' || echo "$fout" | tail -20
fp=$(echo "$fout" | grep -E '^fuzz [a-z_]+: ' | grep -cE ' 0 crashes' || true)
ff=$(echo "$fout" | grep -E '^fuzz [a-z_]+: ' | grep -cvE ' 0 crashes' || true)
if [ "$frc" -ne 0 ] && [ "$ff" -eq 0 ]; then ff=1; fi
add "$fp" "$ff" "fuzz"

finish
