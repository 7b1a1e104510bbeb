#!/usr/bin/env bash
# The whole test suite (`make test`):
#   1. unit tests of src/core (GoogleTest, built with ASan + UBSan)
#   2. pg_regress (test/sql/*.sql against expected/*.out) and
#   3. pgTAP (test/pgtap/*.sql with pg_prove): scripts/installcheck.sh
#   4. reliability (test/reliability: memory flatness over 1,000 calls,
#      cancel / statement_timeout latency and atomicity on a large town,
#      two sessions building, dropping and looking up one map name,
#      lookups under pgbench while maps are rebuilt and dropped, the
#      update from 0.1.0 with maps, pg_dump / pg_restore of maps,
#      partitioned builds with dblink workers, and across a coordinator and
#      two data nodes with PL/Proxy: three more throwaway instances)
#   5. fuzzing (scripts/fuzz.sh, PPC_FUZZ_SECONDS per target, default 30)
# 2 to 4 run against a throwaway cluster (scripts/pgtmp.sh) created in a
# temporary directory and removed afterwards. Ends with "N passed, N failed".
# Installs no packages (scripts/install-deps.sh does); installs the
# extension into the PostgreSQL that PG_CONFIG names (root or sudo).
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

# ---- the throwaway cluster, and the SQL suites on it (make installcheck) ----
tmp=$(mktemp -d /tmp/ppc-test.XXXXXX)
trap 'scripts/pgtmp.sh stop "$tmp"' EXIT
if ! env=$(scripts/pgtmp.sh start "$tmp"); then cat "$tmp"/*.log 2>/dev/null; add 0 1 cluster; finish; fi
# shellcheck disable=SC1090
. "$env"
PPC_TEST_DB=ppc_fixture scripts/installcheck.sh 2>&1 | tee "$tmp/installcheck.log" | grep -v '^[0-9]* passed, [0-9]* failed$'
last=$(tail -1 "$tmp/installcheck.log")
ip=$(echo "$last" | grep -oE '^[0-9]+ passed' | grep -oE '[0-9]+' || echo 0)
if_=$(echo "$last" | grep -oE '[0-9]+ failed$' | grep -oE '[0-9]+' || echo 1)
passed=$((passed + ip)); failed=$((failed + if_))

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
reliability "lookups during rebuilds and drops" test/reliability/storage.sh ppc_rel
reliability "partitioned builds with workers (dblink)" test/reliability/partition_workers.sh ppc_rel
reliability "PL/Proxy: a coordinator and two data nodes" test/reliability/plproxy.sh
reliability "update 0.1.0 -> 0.2.0 with maps" test/reliability/upgrade.sh ppc_upgrade
reliability "pg_dump / pg_restore of maps" test/reliability/dump_restore.sh ppc_dump

# ---- 5. fuzzing (libFuzzer, bounded time) ----
echo "== fuzz (${PPC_FUZZ_SECONDS:-30} s per target; building build-fuzz/ with clang first: a few minutes on a clean clone)"
scripts/fuzz.sh "${PPC_FUZZ_SECONDS:-30}" >"$tmp/fuzz.log" 2>&1 &
fpid=$!
tail -n +1 -f "$tmp/fuzz.log" --pid=$fpid | grep --line-buffered -E '^fuzz'
wait $fpid
frc=$?
fout=$(cat "$tmp/fuzz.log")
[ "$frc" -eq 0 ] || echo "$fout" | tail -20
fp=$(echo "$fout" | grep -E '^fuzz [a-z_]+: ' | grep -cE ' 0 crashes' || true)
ff=$(echo "$fout" | grep -E '^fuzz [a-z_]+: ' | grep -cvE ' 0 crashes' || true)
if [ "$frc" -ne 0 ] && [ "$ff" -eq 0 ]; then ff=1; fi
add "$fp" "$ff" "fuzz"

finish
