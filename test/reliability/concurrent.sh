#!/usr/bin/env bash
# Two sessions at once on one map name (`make test` runs it).
#
#   test/reliability/concurrent.sh DATABASE
#
# A map name is claimed when a build (or drop) starts, by a lock only ppc
# takes (src/pg/owner.c):
#   * a second build of the same name by the same role waits, with a
#     NOTICE, until the first build's transaction ends, then replaces its map
#     (no "duplicate key" error, no build thrown away);
#   * another role's build of a name being built waits likewise and then
#     fails at once with insufficient_privilege: it runs no build of its own;
#   * a drop waits for the build and then drops its map (its tables are
#     retired, and gone after ppc_vacuum_maps());
#   * lookups of the map (by another role, granted SELECT on its tables)
#     never wait for a rebuild or a drop in progress.
# Both roles may create in schema public (PostgreSQL 15 grants that to no
# ordinary role): a map is made of tables in the first schema of search_path.
# Uses the fixture town "small" (test/fixtures.sh). Prints "ok N - ..." /
# "not ok N - ..." lines. libpq environment variables give the server.
set -uo pipefail
db=${1:?usage: concurrent.sh DATABASE}
tmp=$(mktemp -d /tmp/ppc-concurrent.XXXXXX)
n=0
bad=0
ok() { n=$((n + 1)); echo "ok $n - $1"; }
notok() { n=$((n + 1)); bad=$((bad + 1)); echo "not ok $n - $1"; }
q() { psql -qXAt -v ON_ERROR_STOP=1 -d "$db" "$@"; }
now() { date +%s.%N; }
calc() { awk "BEGIN { printf \"%.3f\", $1 }"; }
less() { awk "BEGIN { exit !($1 < $2) }"; }
cleanup() {
  q -c "SELECT ppc_drop_map(name) FROM ppc.map WHERE name LIKE 'cc\_%'" >/dev/null 2>&1
  q -c "DROP OWNED BY regress_ppc_cc_alice, regress_ppc_cc_bob; DROP ROLE IF EXISTS regress_ppc_cc_alice, regress_ppc_cc_bob" >/dev/null 2>&1
  rm -rf "$tmp"
}
trap cleanup EXIT
cleanup_roles() { q -c "DROP OWNED BY regress_ppc_cc_alice, regress_ppc_cc_bob; DROP ROLE IF EXISTS regress_ppc_cc_alice, regress_ppc_cc_bob" >/dev/null 2>&1; }
cleanup_roles
q -c "CREATE ROLE regress_ppc_cc_alice LOGIN; CREATE ROLE regress_ppc_cc_bob LOGIN;
      GRANT SELECT ON small_edges, small_parcels TO regress_ppc_cc_alice, regress_ppc_cc_bob;
      GRANT CREATE ON SCHEMA public TO regress_ppc_cc_alice, regress_ppc_cc_bob;" >/dev/null
build() { echo "SELECT count(*) FROM ppc_build_map('small_edges', 'small_parcels', '$1');"; }
as() { local role=$1; shift; PGOPTIONS="-c client_min_messages=notice" psql -qXAt -d "$db" -U "$role" "$@"; }
# a session that builds (or drops) in a transaction and holds it open for $2 s
hold() { # role sql seconds out
  as "$1" -c "BEGIN" -c "$2" -c "SELECT pg_sleep($3)" -c "COMMIT" >"$4.out" 2>"$4.err" &
}
# waits until the session $1 (application_name) holds the name's lock
wait_started() {
  local i=0
  until [ "$(q -c "SELECT count(*) FROM pg_stat_activity WHERE query LIKE 'SELECT pg_sleep%' AND usename = '$1' AND state = 'active'")" -gt 0 ]; do
    sleep 0.05; i=$((i + 1)); [ $i -gt 400 ] && break
  done
}
# while_held ROLE1 SQL1 SECONDS ROLE2 SQL2: ROLE1 runs SQL1 in a transaction
# held open SECONDS s; once it is in its sleep, ROLE2 runs SQL2 (output in
# $tmp/s2.out and .err); sets rc (SQL2's) and t2 (how long SQL2 took)
while_held() {
  hold "$1" "$2" "$3" "$tmp/s1"
  wait_started "$1"
  t0=$(now)
  as "$4" -c "$5" >"$tmp/s2.out" 2>"$tmp/s2.err"
  rc=$?
  t2=$(calc "$(now) - $t0")
  wait
}

# ---- 1. the same role builds one name twice at once
as regress_ppc_cc_alice -c "$(build "cc_one")" >/dev/null 2>&1
first=$(q -c "SELECT id FROM ppc.map WHERE name = 'cc_one'")
# bob may read alice's map (a rebuild keeps the grants on its new tables)
as regress_ppc_cc_alice >/dev/null <<'SQL'
SELECT format('GRANT SELECT ON %s, %s, %s, %s TO regress_ppc_cc_bob', face_table, edge_table, region_table, anomaly_table)
FROM ppc.map WHERE name = 'cc_one' \gexec
SQL
while_held regress_ppc_cc_alice "$(build "cc_one")" 2 regress_ppc_cc_alice "$(build "cc_one")"
if [ $rc -eq 0 ] && grep -q "waiting for another session's build or drop of map \"cc_one\"" "$tmp/s2.err"; then
  ok "a second build of the same name waits with a NOTICE (${t2} s) and succeeds"
else
  notok "a second build of the same name: rc $rc"; sed "s/^/# s2: /" "$tmp/s2.err"; sed "s/^/# s1: /" "$tmp/s1.err"
fi
if ! grep -q "duplicate key" "$tmp/s1.err" "$tmp/s2.err" && [ "$(q -c "SELECT count(*) FROM ppc.map WHERE name = 'cc_one'")" = 1 ] &&
   [ "$(q -c "SELECT id FROM ppc.map WHERE name = 'cc_one'")" != "$first" ] &&
   [ "$(q -c "SELECT count(*) FROM ppc.map m, pg_class c WHERE m.name = 'cc_one' AND c.oid = m.region_table
              AND c.relowner = 'regress_ppc_cc_alice'::regrole")" = 1 ]; then
  ok "one map of that name, the second build's (alice's tables), and no duplicate-key error"
else
  notok "after two builds of one name: catalog rows (id, regions table): $(q -c "SELECT string_agg(id || ' ' || region_table::text, ', ' ORDER BY id) FROM ppc.map WHERE name = 'cc_one'")"
  cat "$tmp/s1.err" "$tmp/s2.err"
fi
if less 1.0 "$t2"; then ok "the second build waited for the first transaction (${t2} s)"; else notok "the second build did not wait (${t2} s)"; fi

# ---- 2. another role asks for a name that is being built
while_held regress_ppc_cc_alice "$(build "cc_two")" 2 regress_ppc_cc_bob "$(build "cc_two")"
if [ $rc -ne 0 ] && grep -q 'ppc: map "cc_two" belongs to role regress_ppc_cc_alice' "$tmp/s2.err" &&
   ! grep -q "ppc: M1 load" "$tmp/s2.err"; then
  ok "another role's build of a name being built waits, then fails without building (${t2} s)"
else
  notok "another role's build of a name being built: rc $rc"; cat "$tmp/s2.err"
fi
t0=$(now)
as regress_ppc_cc_bob -c "$(build "cc_two")" >"$tmp/s3.out" 2>"$tmp/s3.err"
t3=$(calc "$(now) - $t0")
if grep -q 'belongs to role regress_ppc_cc_alice' "$tmp/s3.err" && less "$t3" 1.0; then
  ok "once it exists, another role's build of that name fails at once (${t3} s)"
else
  notok "another role's build of an existing name (${t3} s)"; cat "$tmp/s3.err"
fi

# ---- 3. a drop during a (re)build waits, then drops the built map
# (of a map that exists: a drop during the first build of a name does not
# wait in 0.2.0 but fails at once with "there is no map", see the report)
as regress_ppc_cc_alice -c "$(build "cc_three")" >/dev/null 2>&1
first3=$(q -c "SELECT id FROM ppc.map WHERE name = 'cc_three'")
hold regress_ppc_cc_alice "$(build "cc_three")" 2 "$tmp/s1"
wait_started regress_ppc_cc_alice
t0=$(now)
out=$(as regress_ppc_cc_alice -c "SELECT ppc_drop_map('cc_three')" 2>"$tmp/d.err")
t2=$(calc "$(now) - $t0")
wait
if [ "$out" = t ] && less 1.0 "$t2" && [ "$(q -c "SELECT count(*) FROM ppc.map WHERE name = 'cc_three'")" = 0 ] &&
   [ "$(q -c "SELECT count(*) FROM ppc.map_face WHERE map = 'cc_three'")" = 0 ] &&
   [ "$(q -c "SELECT count(*) FROM ppc.retired r JOIN pg_class c ON c.oid = r.relid
              WHERE r.map_name = 'cc_three' AND r.map_id <> ${first3:-0}")" = 4 ]; then
  ok "a drop during a rebuild waits (${t2} s) and then drops the rebuilt map (its four tables retired)"
else
  notok "a drop during a rebuild: '$out' after ${t2} s"; cat "$tmp/d.err"
fi
q -c "SELECT ppc_vacuum_maps()" >/dev/null
left=$(q -c "SELECT count(*) FROM pg_class WHERE relname LIKE 'cc\_three\_ppc%' AND relkind = 'r'")
if [ "$left" = 0 ] && [ "$(q -c "SELECT count(*) FROM ppc.retired WHERE map_name = 'cc_three'")" = 0 ]; then
  ok "ppc_vacuum_maps() then drops the dropped map's tables"
else
  notok "after ppc_vacuum_maps(): $left tables of the dropped map left"
fi

# ---- 4. lookups during a rebuild and during a drop never wait
pt=$(q -c "SELECT ST_AsEWKT(ST_PointOnSurface(geom)) FROM ppc.map_region WHERE map = 'cc_one' AND postcode IS NOT NULL ORDER BY region_id LIMIT 1")
pc=$(q -c "SELECT ppc_postcode('$pt'::geometry, 'cc_one')")
for what in rebuild drop; do
  if [ $what = rebuild ]; then sql=$(build "cc_one"); else sql="SELECT ppc_drop_map('cc_one')"; fi
  hold regress_ppc_cc_alice "$sql" 1.5 "$tmp/s1"
  wait_started regress_ppc_cc_alice
  t0=$(now)
  got=$(as regress_ppc_cc_bob -c "SELECT ppc_postcode('$pt'::geometry, 'cc_one')" -c "SELECT count(*) FROM ppc_locate_many(ARRAY['$pt'::geometry], 'cc_one') WHERE postcode = '$pc'" 2>&1 | tr '\n' ' ')
  t2=$(calc "$(now) - $t0")
  wait
  if [ "$got" = "$pc 1 " ] && less "$t2" 0.5; then
    ok "a lookup during a $what answers from the committed map at once (${t2} s)"
  else
    notok "a lookup during a $what: '$got' in ${t2} s (want '$pc 1 ')"
  fi
done

# ---- 5. a build never waits for another session's vacuum of retired tables
# (that session drops them and deletes their rows, uncommitted: this build's
# own vacuum skips those rows instead of waiting to note "in use" on them)
as regress_ppc_cc_alice -c "$(build "cc_vac")" >/dev/null 2>&1
as regress_ppc_cc_alice -c "SELECT ppc_drop_map('cc_vac')" >/dev/null 2>&1
sleep 0.2
retired=$(q -c "SELECT count(*) FROM ppc.retired")
while_held regress_ppc_cc_alice "SELECT ppc_vacuum_maps()" 2 regress_ppc_cc_alice "$(build "cc_other")"
if [ $rc -eq 0 ] && [ "$retired" -gt 0 ] && less "$t2" 1.5; then
  ok "a build during another session's vacuum of $retired retired tables does not wait (${t2} s)"
else
  notok "a build during another session's vacuum: rc $rc, $retired retired tables, ${t2} s (want < 1.5 s)"
  sed "s/^/# s2: /" "$tmp/s2.err"
fi

echo "concurrent: $((n - bad)) passed, $bad failed"
[ "$bad" -eq 0 ]
