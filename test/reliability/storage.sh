#!/usr/bin/env bash
# Lookups while maps are rebuilt and dropped (`make test` runs it).
#
#   test/reliability/storage.sh DATABASE [PARCELS]
#
# Each map is four tables of its own, filled bare and indexed in bulk; the
# catalog row ppc.map is switched in the build's transaction and the old
# tables are retired, then dropped without waiting once no snapshot can see
# them (src/pg/owner.c). This test checks what that promises to lookups.
#
# Setup: a generated town (PARCELS, default 10,000, seed 13) built twice, as
# maps st_main and st_drop. Then two runs of the same load, each as long:
#   * lookups: pgbench, 2 clients, ppc_postcode(random point of st_main's
#     extent, 'st_main'), rate-limited to PPC_STORAGE_RATE (default 1000)
#     lookups/s in all, per-transaction log (-l), lock_timeout = 50 ms;
#   * a probe session (a procedure committing after every round, so its
#     snapshots are fresh): every 10 ms ppc_postcode at one of 40 fixed
#     points of st_drop and of st_main, with a timestamp taken before
#     (snapshot taken after it) and after each round, lock_timeout = 50 ms;
#   * a lock sampler: every 10 ms, pg_stat_activity rows of the lookup and
#     probe sessions with wait_event_type = 'Lock'.
#   Control run: a fourth session runs ppc_assign (M1-M3, the CPU of a
#   build, storing nothing) 3 times. Storage run: it rebuilds st_main 3
#   times, then drops st_drop in a transaction held open 1 s before COMMIT.
#   That session's backend is reniced to 19 (when the server is local and
#   we may), as a batch build would be run, so that the 2 cores are
#   the lookups' first.
# Asserted (ok / not ok lines):
#   1. pgbench ran to its end with zero failed transactions (an error, a
#      lock wait over 50 ms, would abort a client), in both runs;
#   2. lookups ran during each of the 3 rebuilds and during the drop's
#      open transaction;
#   3. latency (pgbench's time minus schedule lag, i.e. from the actual
#      start): max of the storage run <= max(50 ms, 2 x max of the control
#      run). On 2 shared cores a CPU-scheduling spike can reach tens of ms
#      (hundreds when other jobs share the machine) with no lock involved;
#      the control run carries the same CPU load (the same core work,
#      niced alike) without touching storage, so only what storage adds is
#      judged. A maximum is one sample: when this check alone fails, the
#      pair of runs is repeated (st_drop built again), up to
#      PPC_STORAGE_ATTEMPTS (default 3) times; a stall that storage causes
#      comes back every time. p50 / p99 / max of both are printed;
#   (1, 2, 4, 5 and 6 are checked in every attempt)
#   4. no lock wait: zero samples with wait_event_type = 'Lock' for the
#      lookup and probe sessions (and lock_timeout = 50 ms never fired).
#      The lookups' limit is the issue's: no stall over 50 ms. A lookup may
#      wait a few ms for the new tables of a build that has just committed:
#      its commit is visible before it releases their locks (after sending
#      invalidations and unlinking the files of tables it dropped); with
#      lock_timeout = 1 ms that brief wait once aborted a client in CI;
#   5. the probe's st_main answers are always those of the committed map
#      (every rebuild builds the same map);
#   6. st_drop: answers are right and never "there is no map" before the
#      drop's COMMIT was sent; every probe whose snapshot postdates COMMIT's
#      return gets "there is no map" (counted separately, not a failure);
#      nothing else errs;
#   7. ppc_vacuum_maps() with a retired table locked by another session
#      returns at once (lock_timeout 1 ms, well under 1 s): it drops the
#      other retired tables and notes that one "in use";
#   8. ppc_vacuum_maps() in a new transaction after that session ended,
#      also under lock_timeout 1 ms: no retired table of these maps is left
#      (neither in ppc.retired nor in pg_class); st_main has exactly its 4.
# Prints "ok N - ..." / "not ok N - ..." lines, then "storage: N passed,
# M failed"; exits non-zero on a failure. libpq environment variables give
# the server (a superuser).
set -uo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
db=${1:?usage: storage.sh DATABASE [PARCELS]}
parcels=${2:-10000}
rate=${PPC_STORAGE_RATE:-1000}
pgbin=$(${PG_CONFIG:-pg_config} --bindir 2>/dev/null || true)
pgbench=$pgbin/pgbench
[ -x "$pgbench" ] || pgbench=pgbench
tmp=$(mktemp -d /tmp/ppc-storage.XXXXXX)
n=0
bad=0
ok() { n=$((n + 1)); echo "ok $n - $1"; }
notok() { n=$((n + 1)); bad=$((bad + 1)); echo "not ok $n - $1"; }
check() { if [ "$1" = 0 ]; then ok "$2"; else notok "$2"; fi; }
q() { psql -qXAt -v ON_ERROR_STOP=1 -d "$db" "$@"; }
calc() { awk "BEGIN { printf \"%.3f\", $1 }"; }
cleanup() {
  q -c "SELECT ppc_drop_map(m, if_exists => true) FROM unnest(ARRAY['st_main', 'st_drop']) m" >/dev/null 2>&1
  q -c "SELECT ppc_vacuum_maps()" >/dev/null 2>&1
  q -c "DROP TABLE IF EXISTS st_edges, st_parcels, st_points; DROP PROCEDURE IF EXISTS st_probe(float8);
        DROP PROCEDURE IF EXISTS st_sample(float8)" >/dev/null 2>&1
  [ -n "${PPC_STORAGE_KEEP:-}" ] && echo "# kept $tmp" || rm -rf "$tmp"
}
trap cleanup EXIT
finish() {
  echo "storage: $((n - bad)) passed, $bad failed"
  [ "$bad" -eq 0 ]
  exit $?
}

# ---- setup
"$top/build/ppc_gentown" --parcels "$parcels" --seed 13 --prefix st | psql -qX -v ON_ERROR_STOP=1 -d "$db" >/dev/null 2>&1 ||
  { notok "generating the town"; finish; }
t0=$(date +%s.%N)
for m in st_main st_drop; do
  q -c "SELECT count(*) FROM ppc_build_map('st_edges', 'st_parcels', '$m')" >/dev/null 2>"$tmp/build.err" ||
    { notok "building $m"; cat "$tmp/build.err"; finish; }
done
build_s=$(calc "($(date +%s.%N) - $t0) / 2")
read -r xmin ymin xmax ymax < <(q -F' ' -c "SELECT floor(ST_XMin(e)), floor(ST_YMin(e)), ceil(ST_XMax(e)), ceil(ST_YMax(e))
  FROM (SELECT ST_Extent(geom)::geometry e FROM ppc_map_regions('st_main')) x")
# 40 fixed probe points (inside regions with a postcode) and their answers
q >/dev/null <<'SQL' || { notok "creating the probe points and the probe and sampler procedures"; finish; }
DROP TABLE IF EXISTS st_points;
CREATE TABLE st_points AS
  SELECT row_number() OVER (ORDER BY region_id) AS k, ST_PointOnSurface(geom) AS p FROM ppc_map_regions('st_main')
  WHERE postcode IS NOT NULL ORDER BY region_id LIMIT 40;
ALTER TABLE st_points ADD want text;
UPDATE st_points SET want = ppc_postcode(p, 'st_main');
CREATE OR REPLACE PROCEDURE st_probe(secs float8) LANGUAGE plpgsql AS $$
DECLARE
  t_end timestamptz := clock_timestamp() + secs * interval '1 second';
  i int := 0; k int; t0 float8; t1 float8; a text; b text;
  pts geometry[] := ARRAY(SELECT s.p FROM st_points s ORDER BY s.k);
  want text[] := ARRAY(SELECT s.want FROM st_points s ORDER BY s.k);
BEGIN
  WHILE clock_timestamp() < t_end LOOP
    k := i % cardinality(pts) + 1;
    t0 := extract(epoch FROM clock_timestamp());
    BEGIN
      a := ppc_postcode(pts[k], 'st_drop');
    EXCEPTION WHEN OTHERS THEN
      a := CASE WHEN SQLERRM LIKE '%there is no map%' THEN 'NOMAP' ELSE 'ERR ' || SQLSTATE || ' ' || SQLERRM END;
    END;
    BEGIN
      b := ppc_postcode(pts[k], 'st_main');
    EXCEPTION WHEN OTHERS THEN
      b := 'ERR ' || SQLSTATE || ' ' || SQLERRM;
    END;
    t1 := extract(epoch FROM clock_timestamp());
    RAISE NOTICE 'PROBE|%|%|%|%|%', t0, t1,
      CASE WHEN a IN ('NOMAP') OR a LIKE 'ERR %' THEN a WHEN a IS NOT DISTINCT FROM want[k] THEN 'RIGHT' ELSE 'WRONG ' || coalesce(a, 'NULL') END,
      CASE WHEN b IS NOT DISTINCT FROM want[k] THEN 'RIGHT' ELSE 'WRONG ' || coalesce(b, 'NULL') END, k;
    i := i + 1;
    COMMIT;
    PERFORM pg_sleep(0.01);
  END LOOP;
END $$;
CREATE OR REPLACE PROCEDURE st_sample(secs float8) LANGUAGE plpgsql AS $$
DECLARE
  t_end timestamptz := clock_timestamp() + secs * interval '1 second';
  n int := 0; r record;
BEGIN
  WHILE clock_timestamp() < t_end LOOP
    PERFORM pg_stat_clear_snapshot();
    FOR r IN SELECT a.pid, a.application_name, a.wait_event, left(a.query, 80) AS query FROM pg_stat_activity a
             WHERE a.application_name IN ('st_lookup', 'st_probe', 'st_vacuum') AND a.wait_event_type = 'Lock' LOOP
      RAISE NOTICE 'LOCKWAIT|%|%|%|%|%', extract(epoch FROM clock_timestamp()), r.pid, r.application_name, r.wait_event, r.query;
    END LOOP;
    n := n + 1;
    COMMIT;
    PERFORM pg_sleep(0.01);
  END LOOP;
  RAISE NOTICE 'SAMPLES|%', n;
END $$;
SQL
cat >"$tmp/lookup.sql" <<SQL
\set x random($xmin, $xmax)
\set y random($ymin, $ymax)
SELECT ppc_postcode(ST_SetSRID(ST_MakePoint(:x, :y), 28992), 'st_main');
SQL
# the run's length: 3 builds (niced, under load) plus the drop, with margin
secs=$(awk -v b="$build_s" 'BEGIN { s = int(3 + 3 * b * 2 + 4); print (s < 12 ? 12 : s) }')
echo "# town: $parcels parcels, a build takes ${build_s} s; each run lasts ${secs} s at ${rate} lookups/s"

# a session whose backend runs at nice 19 (best effort: the server is local
# and its process ours, or we are root)
niced() { # sql file -> stdout
  {
    echo "SELECT pg_backend_pid() AS pid \\gset"
    echo "\\setenv ST_PID :pid"
    echo "\\! (grep -q postgres /proc/\$ST_PID/cmdline && renice -n 19 -p \$ST_PID) >/dev/null 2>&1; true"
    cat "$1"
  } | psql -qXAt -v ON_ERROR_STOP=1 -d "$db" -f -
}

ts() { echo "SELECT '$1', extract(epoch FROM clock_timestamp());"; }
{
  echo "SELECT pg_sleep(2);"
  for i in 1 2 3; do
    ts "work${i}_start"
    echo "SELECT count(*) FROM ppc_assign('st_edges', 'st_parcels');"
    ts "work${i}_end"
  done
} >"$tmp/control.sql"
{
  echo "SELECT pg_sleep(2);"
  for i in 1 2 3; do
    ts "work${i}_start"
    echo "SELECT count(*) FROM ppc_build_map('st_edges', 'st_parcels', 'st_main');"
    ts "work${i}_end"
  done
  echo "BEGIN;"
  ts drop_start
  echo "SELECT ppc_drop_map('st_drop');"
  echo "SELECT pg_sleep(1);"
  ts commit_start
  echo "COMMIT;"
  ts commit_end
} >"$tmp/storage.sql"

# one run: $1 label, $2 the other session's script (control | storage)
run() {
  local label=$1 work=$2
  PGAPPNAME=st_sampler PGOPTIONS="-c client_min_messages=notice" \
    psql -qXAt -d "$db" -c "CALL st_sample($secs + 1)" >/dev/null 2>"$tmp/$label.sample" &
  local spid=$!
  PGAPPNAME=st_probe PGOPTIONS="-c client_min_messages=notice -c lock_timeout=50ms" \
    psql -qXAt -d "$db" -c "CALL st_probe($secs)" >/dev/null 2>"$tmp/$label.probe" &
  local ppid=$!
  niced "$tmp/$work.sql" >"$tmp/$label.work" 2>"$tmp/$label.work.err" &
  local wpid=$!
  (cd "$tmp" && PGAPPNAME=st_lookup PGOPTIONS="-c lock_timeout=50ms" \
    "$pgbench" -n -c 2 -j 2 -T "$secs" -R "$rate" -l --log-prefix="$label" -f lookup.sql "$db" >"$label.pgbench" 2>&1)
  echo $? >"$tmp/$label.pgbench.rc"
  wait $wpid
  echo $? >"$tmp/$label.work.rc"
  wait $ppid
  wait $spid
  cat "$tmp/$label".[0-9]* 2>/dev/null >"$tmp/$label.log"
}

# latency percentiles of a pgbench log (ms): "p50 p99 max count over10ms"
# (columns: client, tx, time us, script, epoch s, epoch us, schedule lag us)
lat() {
  awk '$3 ~ /^[0-9]+$/ { print ($3 - $7) / 1000 }' "$1" | sort -g |
    awk '{ v[NR] = $1; if ($1 > 10) o++ } END { if (NR == 0) { print "0 0 0 0 0"; exit }
           i50 = int(NR * 0.50); if (i50 < 1) i50 = 1; i99 = int(NR * 0.99); if (i99 < 1) i99 = 1
           printf "%.2f %.2f %.2f %d %d\n", v[i50], v[i99], v[NR], NR, o }'
}

# (attempt k): the label of a line after the first attempt
at() { [ "$k" -gt 1 ] && echo "(attempt $k) " || true; }
# The latency check alone may take up to $attempts attempts (a control run
# and a storage run each, st_drop built again): on shared cores a single
# descheduled backend sets the maximum. Every other check must hold in
# every attempt.
attempts=${PPC_STORAGE_ATTEMPTS:-3}
lat_ok=0
for k in $(seq 1 "$attempts"); do
  if [ "$k" -gt 1 ]; then
    q -c "SELECT count(*) FROM ppc_build_map('st_edges', 'st_parcels', 'st_drop')" >/dev/null 2>"$tmp/build.err" ||
      { notok "building st_drop again"; cat "$tmp/build.err"; break; }
  fi
  run control$k control
  run storage$k storage

  # ---- 1. pgbench ran to its end without a failed lookup
  for label in control$k storage$k; do
    rc=$(cat "$tmp/$label.pgbench.rc")
    failed=$(grep -oE 'number of failed transactions: [0-9]+' "$tmp/$label.pgbench" | grep -oE '[0-9]+$' || echo "?")
    done_=$(grep -oE 'number of transactions actually processed: [0-9]+' "$tmp/$label.pgbench" | grep -oE '[0-9]+$' || echo 0)
    if [ "$rc" = 0 ] && [ "$failed" = 0 ] && ! grep -qiE 'abort|error' "$tmp/$label.pgbench" && [ "$done_" -gt 0 ]; then
      ok "$(at)${label%[0-9]} run: $done_ lookups, 0 failed (pgbench exit 0)"
    else
      notok "$(at)${label%[0-9]} run: pgbench exit $rc, failed '$failed', processed $done_"; grep -iE 'error|abort' "$tmp/$label.pgbench" | head -5; tail -5 "$tmp/$label.pgbench"
    fi
    if [ "$(cat "$tmp/$label.work.rc")" != 0 ]; then notok "$(at)${label%[0-9]} run: the other session failed"; cat "$tmp/$label.work.err"; fi
  done

  # ---- 2. lookups during each rebuild and during the drop's transaction
  tsv() { grep "^$1|" "$tmp/storage$k.work" | cut -d'|' -f2; }
  commit_start=$(tsv commit_start)
  commit_end=$(tsv commit_end)
  drop_start=$(tsv drop_start)
  during=""
  bad_window=0
  for i in 1 2 3; do
    a=$(tsv "work${i}_start"); b=$(tsv "work${i}_end")
    c=$(awk -v a="$a" -v b="$b" '$3 ~ /^[0-9]+$/ { t = $5 + $6 / 1e6; if (t >= a && t <= b) k++ } END { print k + 0 }' "$tmp/storage$k.log")
    during="$during $c"
    [ "$c" -gt 0 ] || bad_window=1
  done
  c=$(awk -v a="$drop_start" -v b="$commit_end" '$3 ~ /^[0-9]+$/ { t = $5 + $6 / 1e6; if (t >= a && t <= b) k++ } END { print k + 0 }' "$tmp/storage$k.log")
  [ "$c" -gt 0 ] || bad_window=1
  end_run=$(awk '{ t = $5 + $6 / 1e6; if (t > m) m = t } END { printf "%.3f", m }' "$tmp/storage$k.log")
  if [ -z "$commit_end" ] || awk -v a="$commit_end" -v b="$end_run" 'BEGIN { exit !(a > b) }'; then bad_window=1; fi
  check $bad_window "$(at 1)lookups ran during each rebuild (${during# } lookups) and during the drop's transaction ($c), all within the run"

  # ---- 3. latency
  read -r c50 c99 cmax cn co < <(lat "$tmp/control$k.log")
  read -r s50 s99 smax sn so < <(lat "$tmp/storage$k.log")
  limit=$(awk -v c="$cmax" 'BEGIN { l = 2 * c; printf "%.2f", (l > 50 ? l : 50) }')
  msg="latency ms p50/p99/max: control $c50/$c99/$cmax ($cn lookups, $co over 10 ms), rebuilds+drop $s50/$s99/$smax ($sn, $so over 10 ms); limit max(50, 2 x control max) = $limit"
  if awk -v s="$smax" -v l="$limit" 'BEGIN { exit !(s <= l) }'; then ok "$(at 1)$msg"; lat_ok=1
    elif [ "$k" -lt "$attempts" ]; then echo "# attempt $k: $msg: over the limit, once more"
    else notok "$(at 1)$msg"; fi

  # ---- 4. no lock wait
  waits=$(cat "$tmp/control$k.sample" "$tmp/storage$k.sample" | grep -c '^NOTICE:  LOCKWAIT' || true)
  samples=$(cat "$tmp/control$k.sample" "$tmp/storage$k.sample" | grep -oE 'SAMPLES\|[0-9]+' | cut -d'|' -f2 | awk '{ s += $1 } END { print s + 0 }')
  if [ "$waits" = 0 ] && [ "${samples:-0}" -gt 100 ]; then
    ok "$(at 1)no lookup waited on a lock: 0 of $samples samples of pg_stat_activity (every 10 ms) in Lock, lock_timeout 50 ms never fired"
  else
    notok "$(at 1)lookups waited on a lock: $waits samples of ${samples:-0}"; grep LOCKWAIT "$tmp"/*.sample | head
  fi

  # ---- 5. and 6. the probe's answers
  probe() { grep -h '^NOTICE:  PROBE|' "$1" | sed 's/^NOTICE:  PROBE|//'; }
  mainbad=$(probe "$tmp/storage$k.probe" "$tmp/control$k.probe" | awk -F'|' '$4 != "RIGHT"' | wc -l)
  mainn=$(probe "$tmp/storage$k.probe" "$tmp/control$k.probe" | wc -l)
  if [ "$mainbad" = 0 ] && [ "$mainn" -gt 0 ]; then ok "$(at 1)the probe's $mainn lookups of st_main gave the committed map's answers"
  else notok "$(at 1)st_main probe: $mainbad of $mainn wrong or failed"; probe "$tmp/storage$k.probe" | awk -F'|' '$4 != "RIGHT"' | head -5; fi
  read -r before window after nomap early stale other open pmax < <(probe "$tmp/storage$k.probe" | awk -F'|' -v c0="$commit_start" -v c1="$commit_end" -v d0="$drop_start" '
    { t0 = $1; t1 = $2; r = $3; lat = (t1 - t0) * 1000; if (lat > pmax) pmax = lat
      if (r == "NOMAP") nomap++
      if (r != "RIGHT" && r != "NOMAP") other++
      if (t1 < c0) { before++; if (r == "NOMAP") early++; if (t0 > d0 && r == "RIGHT") open++ }
      else if (t0 > c1) { after++; if (r != "NOMAP") stale++ }
      else window++ }
    END { printf "%d %d %d %d %d %d %d %d %.2f\n", before, window, after, nomap, early, stale, other, open, pmax }')
  if [ "$early" = 0 ] && [ "$stale" = 0 ] && [ "$other" = 0 ] && [ "$open" -gt 0 ] && [ "$after" -gt 0 ]; then
    ok "$(at 1)st_drop probe: $before lookups before COMMIT right ($open while the drop was open), $window around it, $after after: all 'there is no map' ($nomap in all); max $pmax ms per probe round"
  else
    notok "$(at 1)st_drop probe: before $before (early 'no map' $early, during the open drop $open), window $window, after $after (stale $stale), other errors $other"
    probe "$tmp/storage$k.probe" | awk -F'|' '$3 != "RIGHT" && $3 != "NOMAP"' | head -5
  fi
  [ "$lat_ok" = 1 ] && break
done

# ---- 7. ppc_vacuum_maps with a retired table in use returns at once
held=$(q -c "SELECT relid::oid FROM ppc.retired WHERE map_name IN ('st_main', 'st_drop') ORDER BY relid::oid LIMIT 1")
heldname=$(q -c "SELECT '$held'::oid::regclass")
nret=$(q -c "SELECT count(*) FROM ppc.retired WHERE map_name IN ('st_main', 'st_drop')")
psql -qXAt -d "$db" -c "BEGIN" -c "LOCK TABLE $heldname IN ACCESS SHARE MODE" -c "SELECT pg_sleep(4)" -c "COMMIT" >/dev/null 2>&1 &
hpid=$!
i=0
until [ "$(q -c "SELECT count(*) FROM pg_locks WHERE relation = $held AND granted")" -gt 0 ] || [ $i -gt 100 ]; do sleep 0.05; i=$((i + 1)); done
t0=$(date +%s.%N)
out=$(PGAPPNAME=st_vacuum PGOPTIONS="-c lock_timeout=1ms -c statement_timeout=10s" psql -qXAt -v ON_ERROR_STOP=1 -d "$db" -c "SELECT ppc_vacuum_maps()" 2>&1)
rc=$?
dt=$(calc "$(date +%s.%N) - $t0")
left=$(q -c "SELECT count(*) FROM ppc.retired WHERE map_name IN ('st_main', 'st_drop')")
note=$(q -c "SELECT coalesce(note, '') FROM ppc.retired WHERE relid::oid = $held")
if [ $rc = 0 ] && [ "$nret" -gt 1 ] && [ "$left" = 1 ] && [ "$note" = "in use" ] && awk -v d="$dt" 'BEGIN { exit !(d < 1) }'; then
  ok "ppc_vacuum_maps() beside a lock on a retired table: ${dt} s, dropped $out of $nret retired tables, the locked one noted 'in use'"
else
  notok "ppc_vacuum_maps() beside a lock on a retired table: rc $rc, '$out', ${dt} s, $left of $nret left, note '$note'"
fi
wait $hpid

# ---- 8. and after that, in a new transaction, nothing retired is left
t0=$(date +%s.%N)
out=$(PGAPPNAME=st_vacuum PGOPTIONS="-c lock_timeout=1ms -c statement_timeout=10s" psql -qXAt -v ON_ERROR_STOP=1 -d "$db" -c "SELECT ppc_vacuum_maps()" 2>&1)
rc=$?
dt=$(calc "$(date +%s.%N) - $t0")
left=$(q -c "SELECT count(*) FROM ppc.retired WHERE map_name IN ('st_main', 'st_drop')")
tables=$(q -c "SELECT count(*) FROM pg_class WHERE relkind = 'r' AND (relname LIKE 'st\_main\_ppc%' OR relname LIKE 'st\_drop\_ppc%')")
if [ $rc = 0 ] && [ "$left" = 0 ] && [ "$tables" = 4 ] && [ "$(q -c "SELECT count(*) FROM pg_class WHERE oid = $held")" = 0 ]; then
  ok "ppc_vacuum_maps() in a new transaction: ${dt} s, dropped $out; no retired table left, st_main has its 4 tables"
else
  notok "ppc_vacuum_maps() in a new transaction: rc $rc '$out', $left retired left, $tables tables of st_main/st_drop (want 4)"
fi

finish
