#!/usr/bin/env bash
# Benchmarks (`make bench`), never run as tests. On a throwaway cluster:
#   1. M1 (ppc_faces) and M1-M4 (ppc_build_map) on generated towns:
#      parcels per second and the backend's peak memory (VmHWM, fresh
#      connection per run); growth exponent between sizes.
#   2. ppc_postcode / ppc_locate under pgbench (2 clients, 2 threads)
#      against a bare GiST ST_Intersects query on the same regions; the
#      batch form ppc_locate_many.
# Sizes: PPC_BENCH_SIZES (default "10000 100000"; add 1000000 for the big run).
# Writes bench/results.md (a Markdown table) and prints it.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
sizes=${PPC_BENCH_SIZES:-"10000 100000"}
secs=${PPC_BENCH_PGBENCH_SECONDS:-10}
dir=$(mktemp -d /tmp/ppc-bench.XXXXXX)
trap 'scripts/pgtmp.sh stop "$dir"' EXIT
. "$(PGTMP_PORT=5495 scripts/pgtmp.sh start "$dir")"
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
measure() {
  local sql=$1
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
  res=$(printf '%s\n' "$script" | PGOPTIONS="-c client_min_messages=warning -c ppc.max_memory=0" psql -qXAt -v ON_ERROR_STOP=1 -f - | tail -2 | paste -sd' ')
  echo "$res"
}

declare -A t_m1 t_all
for n in $sizes; do
  echo "bench: generating $n parcels"
  build/ppc_gentown --parcels "$n" --seed 42 --prefix "b$n" | psql -qX -v ON_ERROR_STOP=1 >/dev/null
  actual=$(psql -XAt -c "SELECT count(*) FROM b${n}_parcels")
  # keep the connection open until we read its peak memory
  read -r dt hwm < <(measure "SELECT count(*) FROM ppc_faces('b${n}_edges', 'b${n}_parcels');")
  t_m1[$n]=$dt
  printf '| %s | M1 ppc_faces | %.2f | %.0f | %s |\n' "$actual" "$dt" "$(echo "$actual / $dt" | awk '{printf "%f", $1/$3}')" "$hwm" >>"$out"
  read -r dt hwm < <(measure "SELECT count(*) FROM ppc_build_map('b${n}_edges', 'b${n}_parcels', 'b$n');")
  t_all[$n]=$dt
  printf '| %s | M1-M4 ppc_build_map (stored) | %.2f | %.0f | %s |\n' "$actual" "$dt" "$(echo "$actual / $dt" | awk '{printf "%f", $1/$3}')" "$hwm" >>"$out"
  core=$(psql -XAt -c "SELECT round(((stats->>'seconds_L1')::numeric + (stats->>'seconds_L2')::numeric + coalesce((stats->>'seconds_S2')::numeric, 0) + coalesce((stats->>'seconds_S25')::numeric, 0) + (stats->>'seconds_M3')::numeric + (stats->>'seconds_M4')::numeric), 2) || ' s (L1 ' || round((stats->>'seconds_L1')::numeric, 2) || ', L2 ' || round((stats->>'seconds_L2')::numeric, 2) || ', S2 ' || round((stats->>'seconds_S2')::numeric, 2) || ', S2.5 ' || round((stats->>'seconds_S25')::numeric, 2) || ', M3 ' || round((stats->>'seconds_M3')::numeric, 2) || ', M4 ' || round((stats->>'seconds_M4')::numeric, 2) || ')' FROM ppc.map WHERE name = 'b$n'")
  echo "| $actual | of which in the core | $core | | |" >>"$out"
  built=$(psql -XAt -c "SELECT round((stats->>'seconds_build')::numeric, 2) FROM ppc.map WHERE name = 'b$n'")
  echo "| $actual | of which before storing (read, M1-M4, rows made) | $built | | |" >>"$out"
done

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
# the map's own tables (a map is stored in four tables of its own)
ft=$(psql -XAt -c "SELECT ppc_map_table('b$big', 'faces')")
et=$(psql -XAt -c "SELECT ppc_map_table('b$big', 'edges')")
rt=$(psql -XAt -c "SELECT ppc_map_table('b$big', 'regions')")
read -r xmin ymin xmax ymax < <(psql -XAt -F' ' -c "SELECT round(ST_XMin(e)), round(ST_YMin(e)), round(ST_XMax(e)), round(ST_YMax(e)) FROM (SELECT ST_Extent(geom)::geometry e FROM $rt) x")
cat >"$dir/locate.sql" <<SQL
\set x random($xmin, $xmax)
\set y random($ymin, $ymax)
SELECT ppc_postcode(ST_SetSRID(ST_MakePoint(:x, :y), 28992), 'b$big');
SQL
cat >"$dir/gist.sql" <<SQL
\set x random($xmin, $xmax)
\set y random($ymin, $ymax)
SELECT postcode FROM $rt WHERE ST_Intersects(geom, ST_SetSRID(ST_MakePoint(:x, :y), 28992)) LIMIT 1;
SQL
cat >"$dir/locate_full.sql" <<SQL
\set x random($xmin, $xmax)
\set y random($ymin, $ymax)
SELECT (ppc_locate(ST_SetSRID(ST_MakePoint(:x, :y), 28992), 'b$big')).postcode;
SQL
tps() { pgbench -n -c 2 -j 2 -T "$secs" -f "$1" 2>/dev/null | awk '/^tps/ {printf "%.0f", $3}'; }
t_pc=$(tps "$dir/locate.sql")
t_gist=$(tps "$dir/gist.sql")
t_full=$(tps "$dir/locate_full.sql")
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
{
  echo
  echo "Reverse geocoding on the $big-parcel map (pgbench, 2 clients, ${secs} s, random points in its extent):"
  echo
  echo "| query | lookups/s |"
  echo "|---|---:|"
  echo "| ppc_postcode(point, map) | $t_pc |"
  echo "| ppc_locate(point, map) (face, parcel, Q) | $t_full |"
  echo "| bare GiST: SELECT postcode FROM <the map's regions table> WHERE ST_Intersects(...) | $t_gist |"
  printf '| ppc_locate_many(%s parcel points), first call (builds the grid) | %.0f points/s |\n' "$batch" "$(awk -v n="$batch" -v t="$dt" 'BEGIN{print n/t}')"
  printf '| ppc_locate_many(%s parcel points), next call | %.0f points/s |\n' "$batch" "$(awk -v n="$batch" -v t="$dt_warm" 'BEGIN{print n/t}')"
} >>"$out"
# The floor of storing a map: the largest map's finished rows, copied to
# plain tables first, inserted again (1) into tables like the map's own,
# whose GiST, GIN and primary-key indexes are maintained row by row (as
# ppc_build_map stored before 0.2.0); (2) the same without the GiST
# indexes; (3) into bare tables whose indexes are built afterwards, in bulk
# (sorted GiST build), as ppc_build_map stores since 0.2.0.
store_floor() { # variant -> seconds
  psql -qXAt -v ON_ERROR_STOP=1 <<SQL | tail -1
SET client_min_messages = warning;
DROP TABLE IF EXISTS fl_face, fl_edge, fl_region;
CREATE TABLE fl_face (LIKE $ft INCLUDING DEFAULTS INCLUDING CONSTRAINTS $([ "$1" = bulk ] || echo INCLUDING INDEXES));
CREATE TABLE fl_edge (LIKE $et INCLUDING DEFAULTS INCLUDING CONSTRAINTS $([ "$1" = bulk ] || echo INCLUDING INDEXES));
CREATE TABLE fl_region (LIKE $rt INCLUDING DEFAULTS INCLUDING CONSTRAINTS $([ "$1" = bulk ] || echo INCLUDING INDEXES));
$([ "$1" = nogist ] && echo "DROP INDEX fl_face_geom_idx, fl_edge_geom_idx, fl_region_geom_idx;")
CHECKPOINT;
SELECT extract(epoch FROM clock_timestamp()) AS t0 \gset
INSERT INTO fl_face SELECT * FROM src_face;
INSERT INTO fl_edge SELECT * FROM src_edge;
INSERT INTO fl_region SELECT * FROM src_region;
$([ "$1" = bulk ] && echo "CREATE INDEX ON fl_face USING gist (geom); CREATE INDEX ON fl_edge USING gist (geom);
CREATE INDEX ON fl_region USING gist (geom); CREATE INDEX ON fl_region USING gin (postcodes);
ALTER TABLE fl_face ADD PRIMARY KEY (face_id); ALTER TABLE fl_edge ADD PRIMARY KEY (edge_id);
ALTER TABLE fl_region ADD PRIMARY KEY (region_id);")
SELECT round((extract(epoch FROM clock_timestamp()) - :t0)::numeric, 2);
SQL
}
psql -qX -v ON_ERROR_STOP=1 -c "CREATE TABLE src_face AS SELECT * FROM $ft" \
  -c "CREATE TABLE src_edge AS SELECT * FROM $et" \
  -c "CREATE TABLE src_region AS SELECT * FROM $rt"
rows=$(psql -XAt -c "SELECT (SELECT count(*) FROM src_face) || ' faces, ' || (SELECT count(*) FROM src_edge) || ' edges, ' || (SELECT count(*) FROM src_region) || ' regions'")
s_row=$(store_floor row)
s_nogist=$(store_floor nogist)
s_bulk=$(store_floor bulk)
psql -qX -c "DROP TABLE fl_face, fl_edge, fl_region, src_face, src_edge, src_region"
{
  echo
  echo "Storing the $big-parcel map's rows ($rows) again from plain tables, without running the core:"
  echo
  echo "| how | seconds |"
  echo "|---|---:|"
  echo "| indexes maintained row by row (GiST, GIN and primary keys; ppc_build_map before 0.2.0) | $s_row |"
  echo "| the same without the GiST indexes | $s_nogist |"
  echo "| bare tables, indexes built afterwards in bulk (ppc_build_map since 0.2.0) | $s_bulk |"
} >>"$out"
cat "$out"
