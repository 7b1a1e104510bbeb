#!/usr/bin/env bash
# Benchmarks (`make bench`), never run as tests. On a throwaway cluster:
#   1. M1 (ppc_faces) and M1-M4 (ppc_build_map) on generated towns:
#      parcels per second and the backend's peak memory (VmHWM, fresh
#      connection per run); growth exponent between sizes.
#      Storing the map (issue 21): the time ppc_build_map reports for it
#      (NOTICE "map ... stored: ... (N s)") next to 0.1's (stored in tables
#      shared by all maps, from bench/results.md of 2026-12-15), split into
#      rows, index builds and ANALYZE as the NOTICE reports them.
#   2. ppc_postcode / ppc_locate under pgbench (2 clients, 2 threads)
#      against a bare GiST ST_Intersects query on the map's own regions
#      table, with the maps of the run present and again with 500 maps
#      present (copies of a small town's map); the medians of
#      PPC_BENCH_REPS (default 3) interleaved runs; the batch form
#      ppc_locate_many.
#   3. bench/isolation.sh: another role's maps against my lookup time.
#   4. the floor of storing: the largest map's rows stored again from
#      plain tables.
# The old numbers are another day's: a shared machine's speed varies by 2-3x;
# bench/compare-0.1.sh measures 0.1 and this version side by side.
# PGTMP_PORT: the throwaway cluster's port (default 5495); PPC_BENCH_ISOLATION=0
# skips 3.
# Sizes: PPC_BENCH_SIZES (default "10000 100000"; add 1000000 for the big run).
# Writes bench/results.md (a Markdown table) and prints it.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
sizes=${PPC_BENCH_SIZES:-"10000 100000"}
secs=${PPC_BENCH_PGBENCH_SECONDS:-10}
dir=$(mktemp -d /tmp/ppc-bench.XXXXXX)
trap 'scripts/pgtmp.sh stop "$dir"' EXIT
. "$(PGTMP_PORT=${PGTMP_PORT:-5495} scripts/pgtmp.sh start "$dir")"
reps=${PPC_BENCH_REPS:-3}
psql -qX -c "CREATE DATABASE bench" && export PGDATABASE=bench
psql -qX -c "CREATE EXTENSION ppc CASCADE" 2>/dev/null
out=bench/results.md
{
  echo "Measured $(date -u +%Y-%m-%d) on $(nproc) cores, $(free -g | awk '/Mem:/{print $2}') GiB, $(psql -XAt -c 'SELECT version()' | cut -d, -f1)."
  echo
  echo "| parcels | step | seconds | parcels/s | peak backend MB |"
  echo "|---:|---|---:|---:|---:|"
} >"$out"

# Runs one SQL statement on a fresh connection; prints "seconds peak_MB".
# $2: more PGOPTIONS; $3: a file for its messages (default: none kept).
measure() {
  local sql=$1 opts=${2:-} err=${3:-/dev/null}
  local script="SELECT pg_backend_pid() AS pid \\gset
\\o /dev/null
SELECT extract(epoch FROM clock_timestamp()) AS t0 \\gset
$sql
SELECT extract(epoch FROM clock_timestamp()) - :t0 AS dt \\gset
\\o
\\echo :dt
\\setenv PPC_PID :pid
\\! awk '/VmHWM/{print int(\$2/1024)}' /proc/\$PPC_PID/status"
  local res
  # (the memory ceiling is off: a 1M-parcel build needs about 15 GB)
  res=$(printf '%s\n' "$script" | PGOPTIONS="-c client_min_messages=warning -c ppc.max_memory=0 $opts" psql -qXAt -v ON_ERROR_STOP=1 -f - 2>"$err" | tail -2 | paste -sd' ')
  echo "$res"
}

# 0.1's storing time (tables shared by all maps, indexes kept row by row):
# ppc_build_map minus seconds_build, bench/results.md of 2026-12-15 (same
# machine type: 2 cores, 23 GiB)
declare -A old_store=([10000]=0.45 [100000]=5.54 [1000000]=76.55) old_total=([10000]=0.97 [100000]=12.52 [1000000]=177.51)
declare -A t_m1 t_all store_line
for n in $sizes; do
  echo "bench: generating $n parcels"
  build/ppc_gentown --parcels "$n" --seed 42 --prefix "b$n" | psql -qX -v ON_ERROR_STOP=1 >/dev/null
  actual=$(psql -XAt -c "SELECT count(*) FROM b${n}_parcels")
  # keep the connection open until we read its peak memory
  read -r dt hwm < <(measure "SELECT count(*) FROM ppc_faces('b${n}_edges', 'b${n}_parcels');")
  t_m1[$n]=$dt
  printf '| %s | M1 ppc_faces | %.2f | %.0f | %s |\n' "$actual" "$dt" "$(echo "$actual / $dt" | awk '{printf "%f", $1/$3}')" "$hwm" >>"$out"
  read -r dt hwm < <(measure "SELECT count(*) FROM ppc_build_map('b${n}_edges', 'b${n}_parcels', 'b$n');" \
    "-c client_min_messages=notice -c ppc.report_timings=on" "$dir/build$n.err")
  t_all[$n]=$dt
  printf '| %s | M1-M4 ppc_build_map (stored) | %.2f | %.0f | %s |\n' "$actual" "$dt" "$(echo "$actual / $dt" | awk '{printf "%f", $1/$3}')" "$hwm" >>"$out"
  core=$(psql -XAt -c "SELECT round(((stats->>'seconds_L1')::numeric + (stats->>'seconds_L2')::numeric + coalesce((stats->>'seconds_S2')::numeric, 0) + coalesce((stats->>'seconds_S25')::numeric, 0) + (stats->>'seconds_M3')::numeric + (stats->>'seconds_M4')::numeric), 2) || ' s (L1 ' || round((stats->>'seconds_L1')::numeric, 2) || ', L2 ' || round((stats->>'seconds_L2')::numeric, 2) || ', S2 ' || round((stats->>'seconds_S2')::numeric, 2) || ', S2.5 ' || round((stats->>'seconds_S25')::numeric, 2) || ', M3 ' || round((stats->>'seconds_M3')::numeric, 2) || ', M4 ' || round((stats->>'seconds_M4')::numeric, 2) || ')' FROM ppc.map WHERE name = 'b$n'")
  echo "| $actual | of which in the core | $core | | |" >>"$out"
  built=$(psql -XAt -c "SELECT round((stats->>'seconds_build')::numeric, 2) FROM ppc.map WHERE name = 'b$n'")
  echo "| $actual | of which before storing (read, M1-M4) | $built | | |" >>"$out"
  # storing: the build's own NOTICE, which splits it: "(S s: rows R, indexes I,
  # ANALYZE A; the build freed in F s)"
  stored=$(grep -oE 'map "b'"$n"'" stored: .*' "$dir/build$n.err" | tail -1)
  s_store=$(echo "$stored" | grep -oE '\(([0-9.]+) s' | tr -d '( s')
  rows=$(echo "$stored" | sed -E 's/^map "[^"]*" stored: //; s/ \(.*$//')
  split="| $(echo "$stored" | grep -oE 'rows [0-9.]+' | cut -d' ' -f2) | $(echo "$stored" | grep -oE 'indexes [0-9.]+' | cut -d' ' -f2) | $(echo "$stored" | grep -oE 'ANALYZE [0-9.]+' | cut -d' ' -f2) | $(echo "$stored" | grep -oE 'freed in [0-9.]+' | cut -d' ' -f3) |"
  store_line[$n]="| $actual | $rows | $s_store | ${old_store[$n]:-} | $(printf '%.2f' "$dt") | ${old_total[$n]:-} $split"
done
{
  echo
  echo "Storing the map (issue 21): each map in four tables of its own, filled bare, then indexed in bulk and analyzed; old = 0.1 (tables shared by all maps, indexes maintained row by row; 2026-12-15, same machine type, but another day: bench/compare-0.1.sh compares side by side). Storing is what ppc_build_map reports for it (NOTICE \"stored ... (N s)\": everything after seconds_build, including making the rows from the core); the split is the NOTICE's own: rows (creating the tables and writing the rows in batches, as COPY does), indexes (primary keys, GiST on faces and regions, GIN on the postcodes), ANALYZE (faces and regions); freeing the build's core structures comes after and is not storing."
  echo
  echo "| parcels | rows | storing s | old storing s | whole ppc_build_map s | old whole s | rows s | indexes s | ANALYZE s | freeing the build s |"
  echo "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|"
  for n in $sizes; do echo "${store_line[$n]}"; done
} >>"$out"

# growth exponents between consecutive sizes
prev=
for n in $sizes; do
  if [ -n "$prev" ]; then
    awk -v a="${t_all[$prev]}" -v b="${t_all[$n]}" -v na="$prev" -v nb="$n" \
      'BEGIN { printf "\nGrowth exponent of ppc_build_map time from %d to %d parcels: %.2f (1.0 = linear)\n", na, nb, log(b/a)/log(nb/na) }' >>"$out"
  fi
  prev=$n
done

# reverse geocoding on the largest map, after autovacuum's work on the new
# rows is done (it would otherwise run during the measurement)
big=$prev
psql -qX -c "VACUUM ANALYZE"
regions=$(psql -XAt -c "SELECT region_table FROM ppc.map WHERE name = 'b$big'")
read -r xmin ymin xmax ymax < <(psql -XAt -F' ' -c "SELECT round(ST_XMin(e)), round(ST_YMin(e)), round(ST_XMax(e)), round(ST_YMax(e)) FROM (SELECT ST_Extent(geom)::geometry e FROM $regions) x")
pick="\\set x random($xmin, $xmax)
\\set y random($ymin, $ymax)"
printf '%s\n%s\n' "$pick" "SELECT ppc_postcode(ST_SetSRID(ST_MakePoint(:x, :y), 28992), 'b$big');" >"$dir/pc.sql"
printf '%s\n%s\n' "$pick" "SELECT (ppc_locate(ST_SetSRID(ST_MakePoint(:x, :y), 28992), 'b$big')).postcode;" >"$dir/full.sql"
# the bare query reads the map's own regions table
printf '%s\n%s\n' "$pick" "SELECT postcode FROM $regions WHERE ST_Intersects(geom, ST_SetSRID(ST_MakePoint(:x, :y), 28992)) LIMIT 1;" >"$dir/gist.sql"
tps() { pgbench -n -c 2 -j 2 -T "$secs" -f "$1" 2>/dev/null | awk '/^tps/ {printf "%.0f", $3}'; }
median() { tr ' ' '\n' | grep -v '^$' | sort -n | awk '{ v[NR] = $1 } END { print (NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2) }'; }
declare -A lk
lookups() { # label: $reps interleaved runs of the three queries
  local r f
  for r in $(seq 1 "$reps"); do
    for f in pc full gist; do lk[$1.$f]="${lk[$1.$f]:-} $(tps "$dir/$f.sql")"; done
  done
}
maps_before=$(psql -XAt -c "SELECT count(*) FROM ppc.map")
lookups few
# 500 maps present: a small town's map and 499 copies (_ppc_store_map,
# one transaction each)
build/ppc_gentown --parcels 300 --seed 11 --prefix bsmall | psql -qX -v ON_ERROR_STOP=1 >/dev/null
psql -qX -v ON_ERROR_STOP=1 -c "SELECT count(*) FROM ppc_build_map('bsmall_edges', 'bsmall_parcels', 'bsmall_000')" >/dev/null 2>&1
t0=$(date +%s.%N)
for i in $(seq 1 $((499 - maps_before))); do
  printf "SELECT _ppc_store_map('public.bsmall_%03d', m.srid, m.edges_table, m.parcels_table, m.parameters, m.stats, m.q, ARRAY(SELECT f FROM ppc_map_faces('bsmall_000') f), ARRAY(SELECT e FROM ppc_map_edges('bsmall_000') e), ARRAY(SELECT g FROM ppc_map_regions('bsmall_000') g), ARRAY(SELECT a FROM ppc_map_anomalies('bsmall_000') a)) FROM ppc.map m WHERE m.name = 'bsmall_000';\n" "$i"
done | psql -qX -v ON_ERROR_STOP=1 >/dev/null
copies_s=$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
psql -qX -c "VACUUM ANALYZE" -c "CHECKPOINT"
maps_after=$(psql -XAt -c "SELECT count(*) FROM ppc.map")
lookups many
batch=$(psql -XAt -c "SELECT count(*) FROM b${big}_parcels")
# the batch form: cold (a fresh backend builds the map's grid) and warm (the
# next call in the same backend)
read -r dt dt_warm < <(psql -XAt -F' ' <<SQL
\o /dev/null
SELECT extract(epoch FROM clock_timestamp()) AS t0 \gset
SELECT count(*) FROM ppc_locate_many((SELECT array_agg(geom) FROM b${big}_parcels), 'b$big');
SELECT extract(epoch FROM clock_timestamp()) AS t1 \gset
SELECT count(*) FROM ppc_locate_many((SELECT array_agg(geom) FROM b${big}_parcels), 'b$big');
SELECT extract(epoch FROM clock_timestamp()) AS t2 \gset
\o
SELECT :t1 - :t0, :t2 - :t1;
SQL
)
# 0.1 (one table shared by all maps), the 982,697-parcel map, 2026-12-15
declare -A old_lk=([pc]=35137 [full]=26298 [gist]=34052)
{
  echo
  echo "Reverse geocoding on the $big-parcel map (pgbench, 2 clients, ${secs} s, random points in its extent; median of $reps interleaved runs, all runs in brackets) with $maps_before map(s) and with $maps_after maps present (the others: copies of a 300-parcel town's map, made in ${copies_s} s); old: 0.1, one table shared by all maps, on its 982,697-parcel map with 3 maps present:"
  echo
  echo "| query | lookups/s, $maps_before map(s) | lookups/s, $maps_after maps | of bare GiST, $maps_before / $maps_after | old (0.1, 1M map) | old, of bare GiST |"
  echo "|---|---:|---:|---:|---:|---:|"
  for f in pc full gist; do
    case $f in
      pc) label="ppc_postcode(point, map)" ;;
      full) label="ppc_locate(point, map) (face, parcel, Q)" ;;
      gist) label="bare GiST: SELECT postcode FROM <the map's regions table> WHERE ST_Intersects(...) LIMIT 1 (old: ppc.map_region WHERE map = ...)" ;;
    esac
    printf '| %s | %s (%s) | %s (%s) | %.2f / %.2f | %s | %.2f |\n' "$label" "$(echo "${lk[few.$f]}" | median)" "$(echo "${lk[few.$f]}" | sed 's/^ //; s/ /, /g')" \
      "$(echo "${lk[many.$f]}" | median)" "$(echo "${lk[many.$f]}" | sed 's/^ //; s/ /, /g')" \
      "$(awk -v a="$(echo "${lk[few.$f]}" | median)" -v b="$(echo "${lk[few.gist]}" | median)" 'BEGIN { print a / b }')" \
      "$(awk -v a="$(echo "${lk[many.$f]}" | median)" -v b="$(echo "${lk[many.gist]}" | median)" 'BEGIN { print a / b }')" \
      "${old_lk[$f]}" "$(awk -v a="${old_lk[$f]}" -v b="${old_lk[gist]}" 'BEGIN { print a / b }')"
  done
  echo
  echo "| batch form | points/s |"
  echo "|---|---:|"
  printf '| ppc_locate_many(%s parcel points), first call (builds the grid) | %.0f |\n' "$batch" "$(awk -v n="$batch" -v t="$dt" 'BEGIN{print n/t}')"
  printf '| ppc_locate_many(%s parcel points), next call | %.0f |\n' "$batch" "$(awk -v n="$batch" -v t="$dt_warm" 'BEGIN{print n/t}')"
} >>"$out"
# the small maps go (their tables retired and dropped at once: no snapshot
# can see them)
psql -qX -c "SELECT count(*) FROM ppc.map m, ppc_drop_map(m.name) WHERE m.name LIKE 'bsmall%'" -c "SELECT ppc_vacuum_maps()" >/dev/null

# another role's maps against my lookup time
[ "${PPC_BENCH_ISOLATION:-1}" = 0 ] || bench/isolation.sh "$out"

# The floor of storing a map: the largest map's finished rows, copied to
# plain tables first, inserted again (1) into tables with 0.1's indexes
# (primary keys, GiST also on the edges, GIN) maintained row by row, as 0.1
# stored into tables shared by all maps; (2) the same without the GiST
# indexes; (3) into bare tables whose indexes are built afterwards, in bulk
# (sorted GiST build; no GiST on the edges), then ANALYZE of faces and
# regions, as ppc_build_map stores now (but by INSERT ... SELECT, not in
# batches): the split of (3) is "heap indexes analyze total".
store_floor() { # variant -> seconds (bulk: "heap indexes analyze total")
  psql -qXAt -v ON_ERROR_STOP=1 <<SQL | tail -1
SET client_min_messages = warning;
DROP TABLE IF EXISTS fl_face, fl_edge, fl_region;
CREATE TABLE fl_face (LIKE $face INCLUDING DEFAULTS INCLUDING CONSTRAINTS $([ "$1" = bulk ] || echo INCLUDING INDEXES));
CREATE TABLE fl_edge (LIKE $edge INCLUDING DEFAULTS INCLUDING CONSTRAINTS $([ "$1" = bulk ] || echo INCLUDING INDEXES));
CREATE TABLE fl_region (LIKE $regions INCLUDING DEFAULTS INCLUDING CONSTRAINTS $([ "$1" = bulk ] || echo INCLUDING INDEXES));
$([ "$1" = row ] && echo "CREATE INDEX fl_edge_geom_idx ON fl_edge USING gist (geom);")
$([ "$1" = nogist ] && echo "DROP INDEX IF EXISTS fl_face_geom_idx, fl_edge_geom_idx, fl_region_geom_idx;")
CHECKPOINT;
SELECT extract(epoch FROM clock_timestamp()) AS t0 \gset
INSERT INTO fl_face SELECT * FROM src_face;
INSERT INTO fl_edge SELECT * FROM src_edge;
INSERT INTO fl_region SELECT * FROM src_region;
SELECT extract(epoch FROM clock_timestamp()) AS t1 \gset
$([ "$1" = bulk ] && echo "ALTER TABLE fl_face ADD PRIMARY KEY (face_id); CREATE INDEX ON fl_face USING gist (geom);
ALTER TABLE fl_edge ADD PRIMARY KEY (edge_id);
ALTER TABLE fl_region ADD PRIMARY KEY (region_id); CREATE INDEX ON fl_region USING gist (geom);
CREATE INDEX ON fl_region USING gin (postcodes);")
SELECT extract(epoch FROM clock_timestamp()) AS t2 \gset
$([ "$1" = bulk ] && echo "ANALYZE fl_face, fl_region;")
SELECT extract(epoch FROM clock_timestamp()) AS t3 \gset
SELECT $([ "$1" = bulk ] && echo "round((:t1 - :t0)::numeric, 2) || ' ' || round((:t2 - :t1)::numeric, 2) || ' ' || round((:t3 - :t2)::numeric, 2) || ' ' ||") round((:t3 - :t0)::numeric, 2);
SQL
}
face=$(psql -XAt -c "SELECT face_table FROM ppc.map WHERE name = 'b$big'")
edge=$(psql -XAt -c "SELECT edge_table FROM ppc.map WHERE name = 'b$big'")
psql -qX -v ON_ERROR_STOP=1 -c "CREATE TABLE src_face AS SELECT * FROM $face" \
  -c "CREATE TABLE src_edge AS SELECT * FROM $edge" \
  -c "CREATE TABLE src_region AS SELECT * FROM $regions"
rows=$(psql -XAt -c "SELECT (SELECT count(*) FROM src_face) || ' faces, ' || (SELECT count(*) FROM src_edge) || ' edges, ' || (SELECT count(*) FROM src_region) || ' regions'")
s_row=$(store_floor row)
s_nogist=$(store_floor nogist)
read -r b_heap b_idx b_an s_bulk < <(store_floor bulk)
psql -qX -c "DROP TABLE fl_face, fl_edge, fl_region, src_face, src_edge, src_region"
{
  echo
  echo "Storing the $big-parcel map's rows ($rows) again from plain tables, without running the core:"
  echo
  echo "| how | seconds |"
  echo "|---|---:|"
  echo "| indexes maintained row by row (primary keys, GiST, GIN: as 0.1 stored into shared tables) | $s_row |"
  echo "| the same without the GiST indexes | $s_nogist |"
  echo "| bare tables, indexes built afterwards in bulk, then ANALYZE (as ppc_build_map stores now) | $s_bulk (heap $b_heap, indexes $b_idx, ANALYZE $b_an) |"
} >>"$out"
cat "$out"
