#!/usr/bin/env bash
# Cambridge MA against what a user would run instead (issue 18), in one run
# on one machine, interleaved so that the machine's drift hits every method
# alike:
#   plain     the Voronoi map in plain PostGIS SQL: ST_VoronoiPolygons of the
#             address points, each cell labelled with its point's postcodes,
#             ST_Union per postcode set, clipped to the city boundary, into a
#             table (the "fifteen lines" a user writes instead of ppc)
#   build     ppc_build_map(edges, parcels, map) with the defaults, stored
#   voronoi   ppc_voronoi_map(parcels, the city boundary, map), stored
#   edges     ppc_edges_from_polygons(parcel polygons), into a table
#   node      (PPC_BENCH_NODE=1 only, once: 2-13 minutes) the PostGIS route
#             to the same edges, ST_Node(ST_Union(ST_Boundary(geom)))
# Each statement runs on a fresh connection; the time is the statement's own
# (clock_timestamp around it), not psql's start-up.
#
# Needs the dataset loaded (loaders/load.sh cambridge <schema>) into the
# database of the libpq environment; the schema is PPC_CAMBRIDGE_SCHEMA
# (default realdata_cambridge, the one make realdata loads), the city
# boundary is read from ../shared/data (PPC_SHARED_DATA).
#   PPC_BENCH_REPS  rounds (default 5)
# Prints one line per round and the medians with the ratios; appends them to
# bench/results.md when PPC_BENCH_APPEND=1.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
S=${PPC_CAMBRIDGE_SCHEMA:-realdata_cambridge}
data=${PPC_SHARED_DATA:-$top/../shared/data}
reps=${PPC_BENCH_REPS:-5}
PSQL=(psql -qXAt -v ON_ERROR_STOP=1)

if [ "$("${PSQL[@]}" -c "SELECT to_regclass('$S.parcels') IS NOT NULL AND to_regclass('$S.edges') IS NOT NULL")" != t ]; then
  echo "cambridge.sh: no $S.parcels / $S.edges here; load them first: loaders/load.sh cambridge $S" >&2
  exit 2
fi
PPC=$("${PSQL[@]}" -c "SELECT extnamespace::regnamespace FROM pg_extension WHERE extname = 'ppc'")
PG=$("${PSQL[@]}" -c "SELECT extnamespace::regnamespace FROM pg_extension WHERE extname = 'postgis'")
[ -n "$PPC" ] || { echo "cambridge.sh: the ppc extension is not installed here" >&2; exit 2; }
if [ "$("${PSQL[@]}" -c "SELECT to_regclass('$S.boundary') IS NOT NULL")" != t ]; then
  python3 - "$data/cambridge/BOUNDARY_CityBoundary.geojson" "$S" <<'PY' | "${PSQL[@]}" -f -
import json, sys
g = [f['geometry'] for f in json.load(open(sys.argv[1]))['features']]
print("CREATE TABLE %s.boundary AS SELECT ST_Multi(ST_UnaryUnion(ST_Collect("
      "ST_Transform(ST_SetSRID(ST_GeomFromGeoJSON(g), 4326), 26986)))) AS geom FROM unnest(ARRAY[%s]) g;"
      % (sys.argv[2], ", ".join("$j$%s$j$" % json.dumps(x) for x in g)))
PY
fi

# timed <sql>: seconds of the statement on a fresh connection
timed() {
  printf '%s\n' "SET search_path = $PPC, $PG, public; SET client_min_messages = warning;" \
    "SELECT extract(epoch FROM clock_timestamp()) AS t0 \\gset" "$1" \
    "SELECT round((extract(epoch FROM clock_timestamp()) - :t0)::numeric, 3);" |
    "${PSQL[@]}" -f - | tail -1
}

plain="DROP TABLE IF EXISTS $S.bench_plain;
CREATE TABLE $S.bench_plain AS
WITH cell AS (
  SELECT (ST_Dump(ST_VoronoiPolygons(ST_Collect(geom)))).geom AS geom
  FROM $S.parcels WHERE postcode IS NOT NULL),
labelled AS (
  SELECT p.postcode, c.geom
  FROM cell c CROSS JOIN LATERAL (
    SELECT array_to_string(q.postcode, ',') AS postcode FROM $S.parcels q
    WHERE q.postcode IS NOT NULL AND ST_Intersects(c.geom, q.geom)
    ORDER BY q.parcel_id LIMIT 1) p)
SELECT postcode, ST_Multi(ST_CollectionExtract(ST_Intersection(ST_Union(geom), (SELECT geom FROM $S.boundary)), 3)) AS geom
FROM labelled GROUP BY postcode;"
build="SELECT count(*) FROM ppc_build_map('$S.edges', '$S.parcels', '$S.bench_ppc');"
voronoi="SELECT count(*) FROM ppc_voronoi_map('$S.parcels', (SELECT geom FROM $S.boundary), '$S.bench_voronoi');"
edges="DROP TABLE IF EXISTS $S.bench_edges;
CREATE TABLE $S.bench_edges AS SELECT * FROM ppc_edges_from_polygons('$S.parcel_polygons');"
node="DROP TABLE IF EXISTS $S.bench_node;
CREATE TABLE $S.bench_node AS SELECT ST_Node(ST_Union(ST_Boundary(geom))) AS geom FROM $S.parcel_polygons;"

declare -a P B V E
echo "round  plain  build  voronoi  edges   (seconds)"
for r in $(seq 1 "$reps"); do
  P[r]=$(timed "$plain"); B[r]=$(timed "$build"); V[r]=$(timed "$voronoi"); E[r]=$(timed "$edges")
  echo "$r      ${P[r]}  ${B[r]}  ${V[r]}  ${E[r]}   build/plain $(awk -v a="${B[r]}" -v b="${P[r]}" 'BEGIN{printf "%.2f", a/b}')  voronoi/plain $(awk -v a="${V[r]}" -v b="${P[r]}" 'BEGIN{printf "%.2f", a/b}')"
done
med() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END{print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
mp=$(med "${P[@]}"); mb=$(med "${B[@]}"); mv=$(med "${V[@]}"); me=$(med "${E[@]}")
line="Cambridge ($reps rounds, medians): plain PostGIS Voronoi SQL ${mp} s, ppc_build_map ${mb} s ($(awk -v a="$mb" -v b="$mp" 'BEGIN{printf "%.2f", a/b}')x), ppc_voronoi_map ${mv} s ($(awk -v a="$mv" -v b="$mp" 'BEGIN{printf "%.2f", a/b}')x), ppc_edges_from_polygons ${me} s"
if [ "${PPC_BENCH_NODE:-0}" = 1 ]; then
  n=$(timed "$node")
  line="$line; ST_Node(ST_Union(ST_Boundary)) $n s ($(awk -v a="$n" -v b="$me" 'BEGIN{printf "%.0f", a/b}')x ppc_edges_from_polygons)"
fi
echo "$line"
if [ "${PPC_BENCH_APPEND:-0}" = 1 ]; then
  printf '\n%s, %s: %s\n' "$(date -u +%Y-%m-%d)" "$(nproc) cores" "$line" >>"$top/bench/results.md"
fi
"${PSQL[@]}" -c "SET search_path = $PPC, $PG, public; SET client_min_messages = warning;
  SELECT ppc_drop_map('$S.bench_ppc'); SELECT ppc_drop_map('$S.bench_voronoi');
  DROP TABLE IF EXISTS $S.bench_plain, $S.bench_edges, $S.bench_node" >/dev/null
