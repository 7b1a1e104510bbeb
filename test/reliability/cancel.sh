#!/usr/bin/env bash
# Cancel latency and atomicity of a large build (`make test` runs it).
#
#   test/reliability/cancel.sh DATABASE [PARCELS]
#
# Generates a town (seed 5; from 30,000 parcels, 15 % more until its build
# takes more than ten seconds) and builds it once in full (map "rel_big").
# Then:
#   * pg_cancel_backend during each phase of a build (reading the input,
#     M2, the S2.5 split + M3, M4, storing the map): the statement must stop
#     within one second, with SQLSTATE 57014;
#   * statement_timeout: the statement must stop within one second of it;
#   * both again during M2 of one octagonal road face with 100,000 Steiner
#     points (steiner_spacing 1.6 m on 20 km sides), the spacing halved until
#     a full build of it takes three seconds (cancel at a quarter of it, the
#     timeout at half);
#   * after each stop, nothing half-written: a new map name has no rows in
#     ppc.map or the ppc.map_* views and no tables of its own
#     (<name>_ppc<id>_*), and rebuilding "rel_big" left it byte-identical,
#     with the same build number and tables and none of them retired.
# Prints TAP-like "ok N - ..." / "not ok N - ..." lines and the latencies.
# libpq environment variables give the server.
set -uo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
db=${1:?usage: cancel.sh DATABASE [PARCELS]}
parcels=${2:-30000}
tmp=$(mktemp -d /tmp/ppc-cancel.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
n=0
bad=0
ok() { n=$((n + 1)); echo "ok $n - $1"; }
notok() { n=$((n + 1)); bad=$((bad + 1)); echo "not ok $n - $1"; }
q() { psql -qXAt -v ON_ERROR_STOP=1 -d "$db" -c "$1"; }
now() { date +%s.%N; }
calc() { awk "BEGIN { printf \"%.3f\", $1 }"; }
less() { awk "BEGIN { exit !($1 < $2) }"; }


# the fingerprint of a stored map: every row of every table, in order
fingerprint() {
  q "SELECT md5(string_agg(r, '|' ORDER BY r)) FROM (
       SELECT 'm' || m.id || ':' || m.face_table::oid || ',' || m.edge_table::oid || ',' || m.region_table::oid || ','
              || m.anomaly_table::oid || ':' || m.stats::text || m.q AS r FROM ppc.map m WHERE m.name = '$1'
       UNION ALL SELECT 'x' || count(*) FROM ppc.retired x JOIN ppc.map m ON m.id = x.map_id WHERE m.name = '$1'
       UNION ALL SELECT 'f' || f.face_id || ':' || coalesce(f.postcodes::text, '') || md5(ST_AsEWKB(f.geom)) FROM ppc.map_face f WHERE f.map = '$1'
       UNION ALL SELECT 'r' || g.region_id || ':' || coalesce(g.postcode, '') || md5(ST_AsEWKB(g.geom)) FROM ppc.map_region g WHERE g.map = '$1'
       UNION ALL SELECT 'e' || count(*) FROM ppc.map_edge e WHERE e.map = '$1') s"
}
rows_of() {
  q "SELECT (SELECT count(*) FROM ppc.map WHERE name = '$1') + (SELECT count(*) FROM ppc.map_face WHERE map = '$1')
          + (SELECT count(*) FROM ppc.map_edge WHERE map = '$1') + (SELECT count(*) FROM ppc.map_region WHERE map = '$1')
          + (SELECT count(*) FROM ppc.map_anomaly WHERE map = '$1')
          + (SELECT count(*) FROM pg_class WHERE relname ~ ('^' || '$1' || '_ppc[0-9]+_'))"
}

build_sql() { echo "SET ppc.report_timings = on; SELECT count(*) FROM ppc_build_map('rel_edges', 'rel_parcels', '$1');"; }

# ---- the full build, of a town big enough to take more than ten seconds
# (the size grows by 15 % until it does, up to 400,000 parcels: the smallest
# such town, as the cost of freeing the core's structures grows with it)
while :; do
  "$top/build/ppc_gentown" --parcels "$parcels" --seed 5 --prefix rel | psql -qX -v ON_ERROR_STOP=1 -d "$db" >/dev/null 2>&1 ||
    { echo "not ok 1 - generating the town"; exit 1; }
  t0=$(now)
  if ! PGOPTIONS="-c client_min_messages=notice" psql -qXAt -v ON_ERROR_STOP=1 -d "$db" -c "$(build_sql rel_big)" >"$tmp/full.out" 2>"$tmp/full.err"; then
    notok "full build"; cat "$tmp/full.err"; exit 1
  fi
  full=$(calc "$(now) - $t0")
  if less "$full" 10 && [ "$parcels" -lt 400000 ]; then
    echo "# $parcels parcels build in $full s: 15 % more"
    parcels=$((parcels * 115 / 100))
    continue
  fi
  break
done
ok "full build of $parcels parcels in ${full} s"
before=$(fingerprint rel_big)

# one cancelled build: $1 map name, $2 the NOTICE to wait for ('' = none),
# $3 seconds to wait after it, $4 label
max_latency=0
latencies=""
cancel_run() {
  local name=$1 pattern=$2 delay=$3 label=$4 app="ppc_cancel_$RANDOM"
  PGAPPNAME=$app PGOPTIONS="-c client_min_messages=notice" psql -qXAt -d "$db" -c "$(build_sql "$name")" \
    >"$tmp/run.out" 2>"$tmp/run.err" &
  local bg=$! waited=0
  if [ -n "$pattern" ]; then
    until grep -q "$pattern" "$tmp/run.err" 2>/dev/null; do
      sleep 0.02
      waited=$((waited + 1))
      if ! kill -0 $bg 2>/dev/null || [ $waited -gt 6000 ]; then break; fi
    done
  fi
  sleep "$delay"
  if ! kill -0 $bg 2>/dev/null; then
    wait $bg
    notok "$label: the build ended before it could be cancelled"
    return
  fi
  local pid
  pid=$(q "SELECT pid FROM pg_stat_activity WHERE application_name = '$app' AND state = 'active'")
  local t1
  t1=$(now)
  q "SELECT pg_cancel_backend($pid)" >/dev/null
  wait $bg
  local t2 lat
  t2=$(now)
  lat=$(calc "$t2 - $t1")
  latencies="$latencies $label=${lat}s"
  if less "$max_latency" "$lat"; then max_latency=$lat; fi
  if grep -q "canceling statement due to user request" "$tmp/run.err" && less "$lat" 1.0; then
    ok "$label: cancelled in ${lat} s"
  else
    notok "$label: cancel latency ${lat} s (limit 1 s)"; cat "$tmp/run.err"
  fi
  if [ "$name" = rel_big ]; then
    if [ "$(fingerprint rel_big)" = "$before" ]; then ok "$label: the old map is unchanged"; else notok "$label: the old map changed"; fi
  else
    local r
    r=$(rows_of "$name")
    if [ "$r" -eq 0 ]; then ok "$label: no rows of map \"$name\""; else notok "$label: $r rows of map \"$name\" left behind"; fi
  fi
}

cancel_run rel_new "" 1.0 "reading the input"
cancel_run rel_big "ppc: M1 load" 0.1 "M2 skeletonize (rebuild)"
cancel_run rel_new "ppc: M2 skeletonize: .* triangles" 0.3 "S2.5 split"
cancel_run rel_big "ppc: M3 assign" 0.05 "M4 merge (rebuild)"
cancel_run rel_new "ppc: M4 merge" 0.5 "storing the map"

# ---- statement_timeout: the build of the full town takes $full s; stop it at a third
timeout_ms=$(awk "BEGIN { printf \"%d\", $full * 1000 / 3 }")
# (measured by psql's \timing of the statement: the timer starts with it;
# the wall clock around psql adds starting a backend and loading the libraries)
t0=$(now)
PGOPTIONS="-c statement_timeout=${timeout_ms}" psql -qXAt -d "$db" -c '\timing on' -c "$(build_sql rel_timeout)" \
  >"$tmp/to.out" 2>"$tmp/to.err"
wall=$(calc "$(now) - $t0 - $timeout_ms / 1000")
ms=$(grep -oE 'Time: [0-9.]+ ms' "$tmp/to.out" | tail -1 | grep -oE '[0-9.]+' | head -1)
over=$(calc "${ms:-999999} / 1000 - $timeout_ms / 1000")
latencies="$latencies statement_timeout=${over}s"
if grep -q "canceling statement due to statement timeout" "$tmp/to.err" && less "$over" 1.0; then
  ok "statement_timeout ${timeout_ms} ms: stopped ${over} s after it (${wall} s with the connection)"
else
  notok "statement_timeout ${timeout_ms} ms: stopped ${over} s after it (${wall} s with the connection)"; cat "$tmp/to.err"
fi
if [ "$(rows_of rel_timeout)" -eq 0 ]; then ok "statement_timeout: no rows of the map"; else notok "statement_timeout: rows left behind"; fi

# ---- M2 on one face with 100,000 Steiner points: an octagonal road of
# 20 km sides around an addressed block, steiner_spacing 1.6 m
q "SET client_min_messages = warning; DROP TABLE IF EXISTS rel_oct_edges, rel_oct_parcels;
   CREATE TABLE rel_oct_edges AS
     SELECT ST_SetSRID(ST_ExteriorRing(ST_Buffer(ST_MakePoint(150000, 450000), 26131.3, 2)), 28992) AS geom
     UNION ALL SELECT ST_SetSRID(ST_MakeLine(ARRAY[ST_MakePoint(149900, 449900), ST_MakePoint(150100, 449900),
                                                   ST_MakePoint(150100, 450100), ST_MakePoint(149900, 450100),
                                                   ST_MakePoint(149900, 449900)]), 28992);
   CREATE TABLE rel_oct_parcels(parcel_id text, geom geometry, culture_code text, postcode text[]);
   INSERT INTO rel_oct_parcels VALUES ('road', 'SRID=28992;POINT(150000 430000)', '41', NULL),
                                      ('block', 'SRID=28992;POINT(150000 450000)', '11', '{9999ZZ}');" >/dev/null
oct_build() { # $1 spacing, $2 map name: prints the seconds of a full build
  local t0
  t0=$(now)
  psql -qXAt -v ON_ERROR_STOP=1 -d "$db" -c "SELECT count(*) FROM ppc_build_map('rel_oct_edges', 'rel_oct_parcels', '$2', steiner_spacing => $1);" >/dev/null 2>"$tmp/octfull.err" ||
    { cat "$tmp/octfull.err" >&2; return 1; }
  calc "$(now) - $t0"
}
# the spacing halves (four times the points) from 1.6 m until a full build
# takes three seconds, so that the cancel and the timeout below land in M2
# on fast and slow machines alike
spacing=1.6
while :; do
  if ! oct_full=$(oct_build "$spacing" rel_oct_full); then notok "the octagon builds in full"; exit 1; fi
  q "SELECT ppc_drop_map('rel_oct_full')" >/dev/null
  if less "$oct_full" 3 && less 0.2 "$spacing"; then spacing=$(calc "$spacing / 2"); continue; fi
  break
done
oct_timeout_ms=$(awk "BEGIN { printf \"%d\", $oct_full * 1000 / 2 }")
oct_delay=$(calc "$oct_full / 4")
echo "# octagon: steiner_spacing $spacing m builds in $oct_full s; cancel after ${oct_delay} s, statement_timeout ${oct_timeout_ms} ms"
oct_sql="SET ppc.report_timings = on; SELECT count(*) FROM ppc_build_map('rel_oct_edges', 'rel_oct_parcels', 'rel_oct', steiner_spacing => $spacing);"
steiner_cancel() { # label, how: cancel | timeout
  local label=$1 how=$2 app="ppc_cancel_$RANDOM" bg waited=0 t1 lat
  if [ "$how" = timeout ]; then
    PGAPPNAME=$app PGOPTIONS="-c client_min_messages=notice -c statement_timeout=$oct_timeout_ms" psql -qXAt -d "$db" -c '\timing on' \
      -c "$oct_sql" >"$tmp/oct.out" 2>"$tmp/oct.err"
    local ms
    ms=$(grep -oE 'Time: [0-9.]+ ms' "$tmp/oct.out" | tail -1 | grep -oE '[0-9.]+' | head -1)
    lat=$(calc "${ms:-999999} / 1000 - $oct_timeout_ms / 1000")
    if grep -q "canceling statement due to statement timeout" "$tmp/oct.err" && less "$lat" 1.0; then
      ok "$label: statement_timeout $oct_timeout_ms ms stopped it ${lat} s after"
    else
      notok "$label: statement_timeout stopped it ${lat} s after (limit 1 s)"; cat "$tmp/oct.err"
    fi
  else
    PGAPPNAME=$app PGOPTIONS="-c client_min_messages=notice" psql -qXAt -d "$db" -c "$oct_sql" >"$tmp/oct.out" 2>"$tmp/oct.err" &
    bg=$!
    until grep -q "ppc: M1 load" "$tmp/oct.err" 2>/dev/null; do
      sleep 0.02; waited=$((waited + 1))
      if ! kill -0 $bg 2>/dev/null || [ $waited -gt 3000 ]; then break; fi
    done
    sleep "$oct_delay"
    if ! kill -0 $bg 2>/dev/null; then wait $bg; notok "$label: the build ended before it could be cancelled"; cat "$tmp/oct.err"; return; fi
    t1=$(now)
    q "SELECT pg_cancel_backend(pid) FROM pg_stat_activity WHERE application_name = '$app' AND state = 'active'" >/dev/null
    wait $bg
    lat=$(calc "$(now) - $t1")
    if grep -q "canceling statement due to user request" "$tmp/oct.err" && less "$lat" 1.0; then
      ok "$label: cancelled in ${lat} s"
    else
      notok "$label: cancel latency ${lat} s (limit 1 s)"; cat "$tmp/oct.err"
    fi
  fi
  latencies="$latencies $label=${lat}s"
  if [ "$(rows_of rel_oct)" -eq 0 ]; then ok "$label: no rows of the map"; else notok "$label: rows left behind"; fi
}
steiner_cancel "M2 with Steiner points every $spacing m (cancel)" cancel
steiner_cancel "M2 with Steiner points every $spacing m (statement_timeout)" timeout

# ---- the backend and the old map are fine
if q "SELECT count(*) FROM ppc_locate((SELECT geom FROM rel_parcels ORDER BY parcel_id LIMIT 1), 'rel_big')" >/dev/null; then
  ok "ppc_locate on the kept map still works"
else
  notok "ppc_locate on the kept map"
fi
q "SELECT ppc_drop_map('rel_big')" >/dev/null
echo "cancel latencies:$latencies (max ${max_latency} s)"
echo "cancel: $((n - bad)) passed, $bad failed"
[ "$bad" -eq 0 ]
