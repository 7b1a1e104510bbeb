#!/usr/bin/env bash
# 0.1 (every map in tables shared by all maps) against this version (each
# map in tables of its own), on the same machine at the same time: two
# throwaway clusters side by side, every measurement alternated between
# them, so that a shared machine's drift hits both alike (issue 21).
#
#   OLD_PG_CONFIG=/path/to/pg_config bench/compare-0.1.sh [OUT.md]
#
# OLD_PG_CONFIG names a PostgreSQL 15 with ppc 0.1 installed (e.g. a copy
# of /usr/lib/postgresql/15 and /usr/share/postgresql/15 into which a
# checkout of cafffc7 was built with scripts/build.sh && scripts/install.sh);
# PG_CONFIG the one with this version. Both get the same generated town
# (PPC_BENCH_N parcels, default 100,000, seed 42) and:
#   * the map built twice each, alternately (b1, then b2 beside it), the
#     storing time from the build's NOTICE;
#   * b2 dropped, VACUUM ANALYZE; ppc_postcode, ppc_locate and the bare
#     GiST query on b1's regions under pgbench (2 clients, PPC_BENCH_SECONDS,
#     default 5), PPC_BENCH_REPS (default 3) rounds, old and new one after
#     the other for each query;
#   * the same with 500 maps present (a 300-parcel town's map and 498
#     copies: _ppc_store_map here, rows copied into the shared tables in
#     0.1).
# Prints (and appends to OUT.md) medians and the median of the new/old
# ratios of adjacent runs.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-/dev/null}
N=${PPC_BENCH_N:-100000}
secs=${PPC_BENCH_SECONDS:-5}
reps=${PPC_BENCH_REPS:-3}
NEWBIN=$(${PG_CONFIG:-pg_config} --bindir)
OLDBIN=$(${OLD_PG_CONFIG:?OLD_PG_CONFIG names the pg_config of a PostgreSQL with ppc 0.1} --bindir)
W=$(mktemp -d /tmp/ppc-compare.XXXXXX)
chmod 755 "$W" # the clusters inside run as postgres when we are root
PG_CONFIG=$NEWBIN/pg_config PGTMP_PORT=${PGTMP_PORT:-5483} "$top/scripts/pgtmp.sh" start "$W/new" >/dev/null
PG_CONFIG=$OLDBIN/pg_config PGTMP_PORT=$((${PGTMP_PORT:-5483} + 1)) "$top/scripts/pgtmp.sh" start "$W/old" >/dev/null
trap '"$top/scripts/pgtmp.sh" stop "$W/new"; "$top/scripts/pgtmp.sh" stop "$W/old"; rm -rf "$W"' EXIT
on() { # side command...: runs it against that side's cluster and binaries
  local side=$1; shift
  (
    . "$W/$side/env"
    export PGDATABASE=bench
    if [ "$side" = new ]; then PATH=$NEWBIN:$PATH; else PATH=$OLDBIN:$PATH; fi
    "$@"
  )
}
for s in new old; do
  on $s psql -qX -d postgres -c "CREATE DATABASE bench"
  on $s psql -qX -c "CREATE EXTENSION ppc CASCADE" 2>/dev/null
  [ "$(on $s psql -XAt -c "SELECT extversion FROM pg_extension WHERE extname = 'ppc'")" != "" ]
  "$top/build/ppc_gentown" --parcels "$N" --seed 42 --prefix b | on $s psql -qX -v ON_ERROR_STOP=1 >/dev/null 2>&1
  "$top/build/ppc_gentown" --parcels 300 --seed 11 --prefix bsmall | on $s psql -qX -v ON_ERROR_STOP=1 >/dev/null 2>&1
done
vers="new $(on new psql -XAt -c "SELECT extversion FROM pg_extension WHERE extname = 'ppc'"), old $(on old psql -XAt -c "SELECT extversion FROM pg_extension WHERE extname = 'ppc'")"
build() { # side name -> "whole stored"
  local t0 t1 st
  t0=$(date +%s.%N)
  on "$1" env PGOPTIONS="-c client_min_messages=notice -c ppc.report_timings=on -c ppc.max_memory=0" \
    psql -qXAt -v ON_ERROR_STOP=1 -c "SELECT count(*) FROM ppc_build_map('b_edges', 'b_parcels', '$2')" >/dev/null 2>"$W/$1.$2.err"
  t1=$(date +%s.%N)
  st=$(grep -oE 'stored: .*\(([0-9.]+) s\)' "$W/$1.$2.err" | grep -oE '[0-9.]+ s\)$' | tr -d ' s)')
  echo "$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.2f", b - a }') $st"
}
declare -A R
for name in b1 b2; do
  for s in new old; do
    read -r tot st < <(build $s $name)
    R[store.$s]="${R[store.$s]:-} $st"
    R[whole.$s]="${R[whole.$s]:-} $tot"
    echo "compare: build $s $name: $tot s, stored in $st s" >&2
  done
done
on new psql -qXAt -c "SELECT ppc_drop_map('b2')" -c "SELECT ppc_vacuum_maps()" >/dev/null
on old psql -qXAt -c "SELECT ppc_drop_map('b2')" >/dev/null
for s in new old; do on $s psql -qX -c "VACUUM ANALYZE" -c "CHECKPOINT"; done
read -r xmin ymin xmax ymax < <(on new psql -XAt -F' ' -c "SELECT round(ST_XMin(e)), round(ST_YMin(e)), round(ST_XMax(e)), round(ST_YMax(e))
  FROM (SELECT ST_Extent(geom)::geometry e FROM ppc_map_regions('b1')) x")
rt=$(on new psql -XAt -c "SELECT region_table FROM ppc.map WHERE name = 'b1'")
pick="\\set x random($xmin, $xmax)
\\set y random($ymin, $ymax)"
for s in new old; do
  printf '%s\n%s\n' "$pick" "SELECT ppc_postcode(ST_SetSRID(ST_MakePoint(:x, :y), 28992), 'b1');" >"$W/$s.pc.sql"
  printf '%s\n%s\n' "$pick" "SELECT (ppc_locate(ST_SetSRID(ST_MakePoint(:x, :y), 28992), 'b1')).postcode;" >"$W/$s.full.sql"
done
printf '%s\n%s\n' "$pick" "SELECT postcode FROM $rt WHERE ST_Intersects(geom, ST_SetSRID(ST_MakePoint(:x, :y), 28992)) LIMIT 1;" >"$W/new.gist.sql"
printf '%s\n%s\n' "$pick" "SELECT postcode FROM ppc.map_region WHERE map = 'b1' AND ST_Intersects(geom, ST_SetSRID(ST_MakePoint(:x, :y), 28992)) LIMIT 1;" >"$W/old.gist.sql"
tps() { on "$1" pgbench -n -c 2 -j 2 -T "$secs" -f "$W/$1.$2.sql" 2>/dev/null | awk '/^tps/ { printf "%.0f", $3 }'; }
phase() {
  local r f a b
  for r in $(seq 1 "$reps"); do
    for f in pc full gist; do
      a=$(tps new $f); b=$(tps old $f)
      R[$1.$f.new]="${R[$1.$f.new]:-} $a"; R[$1.$f.old]="${R[$1.$f.old]:-} $b"
      R[$1.$f.ratio]="${R[$1.$f.ratio]:-} $(awk -v a="$a" -v b="$b" 'BEGIN { printf "%.3f", a / b }')"
      echo "compare: $1 map(s), round $r, $f: new $a, old $b lookups/s" >&2
    done
  done
}
phase one
for s in new old; do on $s psql -qX -c "SELECT count(*) FROM ppc_build_map('bsmall_edges', 'bsmall_parcels', 'bsmall_000')" >/dev/null 2>&1; done
for i in $(seq 1 498); do
  printf "SELECT _ppc_store_map('public.bsmall_%03d', m.srid, m.edges_table, m.parcels_table, m.parameters, m.stats, m.q, ARRAY(SELECT f FROM ppc_map_faces('bsmall_000') f), ARRAY(SELECT e FROM ppc_map_edges('bsmall_000') e), ARRAY(SELECT g FROM ppc_map_regions('bsmall_000') g), ARRAY(SELECT a FROM ppc_map_anomalies('bsmall_000') a)) FROM ppc.map m WHERE m.name = 'bsmall_000';\n" "$i"
done | on new psql -qX -v ON_ERROR_STOP=1 >/dev/null
on old psql -qX -v ON_ERROR_STOP=1 >/dev/null <<'SQL'
INSERT INTO ppc.map (name, owner, srid, built_at, edges_table, parcels_table, parameters, stats, q, rows_changed, extent)
  SELECT format('bsmall_%s', lpad(i::text, 3, '0')), owner, srid, built_at, edges_table, parcels_table, parameters, stats, q, 0, extent
  FROM ppc.map, generate_series(1, 498) i WHERE name = 'bsmall_000';
INSERT INTO ppc.map_face SELECT format('bsmall_%s', lpad(i::text, 3, '0')), f.face_id, f.parcel_id, f.source_face_id, f.origin, f.postcodes, f.iteration, f.q, f.area, f.region_id, f.geom
  FROM ppc.map_face f, generate_series(1, 498) i WHERE f.map = 'bsmall_000';
INSERT INTO ppc.map_edge SELECT format('bsmall_%s', lpad(i::text, 3, '0')), e.edge_id, e.left_face, e.right_face, e.kind, e.geom
  FROM ppc.map_edge e, generate_series(1, 498) i WHERE e.map = 'bsmall_000';
INSERT INTO ppc.map_region SELECT format('bsmall_%s', lpad(i::text, 3, '0')), g.region_id, g.postcode, g.postcodes, g.n_faces, g.n_addressed, g.n_assigned, g.n_parts, g.q, g.area, g.geom
  FROM ppc.map_region g, generate_series(1, 498) i WHERE g.map = 'bsmall_000';
SQL
for s in new old; do on $s psql -qX -c "VACUUM ANALYZE" -c "CHECKPOINT"; done
maps_new=$(on new psql -XAt -c "SELECT count(*) FROM ppc.map")
maps_old=$(on old psql -XAt -c "SELECT count(*) FROM ppc.map")
phase many
med() { tr ' ' '\n' | grep -v '^$' | sort -g | awk '{ v[NR] = $1 } END { print (NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2) }'; }
all() { echo "$1" | sed 's/^ //; s/ /, /g'; }
{
  echo
  echo "0.1 against this version on the same machine at the same time ($vers; two clusters side by side, runs alternated; $(date -u +%Y-%m-%d), $(nproc) cores shared with other jobs), a $(on new psql -XAt -c 'SELECT count(*) FROM b_parcels')-parcel town:"
  echo
  echo "| measure | new (median; runs) | old (median; runs) | new / old (median of adjacent pairs) |"
  echo "|---|---:|---:|---:|"
  echo "| storing the map, s (NOTICE; b1 then b2 beside it) | $(echo "${R[store.new]}" | med) ($(all "${R[store.new]}")) | $(echo "${R[store.old]}" | med) ($(all "${R[store.old]}")) | $(awk -v a="$(echo "${R[store.new]}" | med)" -v b="$(echo "${R[store.old]}" | med)" 'BEGIN { printf "%.2f", a / b }') |"
  echo "| whole ppc_build_map, s | $(echo "${R[whole.new]}" | med) ($(all "${R[whole.new]}")) | $(echo "${R[whole.old]}" | med) ($(all "${R[whole.old]}")) | $(awk -v a="$(echo "${R[whole.new]}" | med)" -v b="$(echo "${R[whole.old]}" | med)" 'BEGIN { printf "%.2f", a / b }') |"
  for p in one many; do
    for f in pc full gist; do
      case $f in pc) l="ppc_postcode" ;; full) l="ppc_locate" ;; gist) l="bare GiST on the regions (old: ppc.map_region WHERE map = ...)" ;; esac
      n=$([ $p = one ] && echo "1 map" || echo "$maps_new / $maps_old maps")
      echo "| $l, lookups/s, $n | $(echo "${R[$p.$f.new]}" | med) ($(all "${R[$p.$f.new]}")) | $(echo "${R[$p.$f.old]}" | med) ($(all "${R[$p.$f.old]}")) | $(echo "${R[$p.$f.ratio]}" | med) ($(all "${R[$p.$f.ratio]}")) |"
    done
  done
} | tee -a "$out"
