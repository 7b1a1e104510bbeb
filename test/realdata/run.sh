#!/usr/bin/env bash
# Real-data checks: load every dataset with loaders/load.sh into the database
# given by the libpq env vars (PGHOST, PGPORT, PGUSER, PGDATABASE), assert
# facts about the result, print each stage's runtime, and end with
# "N passed, N failed" (exit status 1 when anything failed).
#
# Schemas used (dropped and recreated): realdata_cambridge, realdata_lki_akr,
# realdata_bgt, realdata_dkk, realdata_bag, realdata_synth.
# Needs PostGIS in the database (created if missing and permitted).  When the
# ppc extension is installed, ppc_faces is run on every dataset as well; when
# it is not, ppc.culture_code is created and seeded from sql/install (if
# absent) and the ppc_faces checks are skipped with a note.
set -uo pipefail

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
REPO=$(cd "$HERE/../.." && pwd)
LOAD=$REPO/loaders/load.sh
P=realdata_
PSQL=(psql -X -q -v ON_ERROR_STOP=1 --no-psqlrc)

PASS=0; FAIL=0
q() { "${PSQL[@]}" -At -c "SET client_min_messages = warning; $1"; }
ok()   { PASS=$((PASS + 1)); echo "  ok   $1"; }
bad()  { FAIL=$((FAIL + 1)); echo "  FAIL $1${2:+ -- $2}"; }
# check <description> <SQL yielding one boolean>
check() {
  local r; r=$(q "$2" 2>&1)
  if [ "$r" = t ]; then ok "$1"; else bad "$1" "got: ${r:-<nothing>}"; fi
}
# fact <description> <SQL yielding one value>  (printed, not asserted)
fact() { echo "  ..   $1: $(q "$2" 2>&1)"; }
rep() { echo "(SELECT value FROM ${P}$1.load_report WHERE key = '$2')"; }
now() { date +%s.%N; }
secs() { awk -v a="$(now)" -v b="$1" 'BEGIN{printf "%.2f", a-b}'; }
T0=$(now)
TMPDIR_RD=$(mktemp -d /tmp/ppc-realdata.XXXXXX)
trap 'rm -rf "$TMPDIR_RD"' EXIT

echo "== realdata: database ${PGDATABASE:-?} on ${PGHOST:-local}:${PGPORT:-5432}"
if ! q "CREATE EXTENSION IF NOT EXISTS postgis" >/dev/null; then
  echo "PostGIS not available"; echo "0 passed, 1 failed"; exit 1
fi
PG_SCHEMA=$(q "SELECT extnamespace::regnamespace FROM pg_extension WHERE extname = 'postgis'")
PPC_SCHEMA=$(q "SELECT extnamespace::regnamespace FROM pg_extension WHERE extname = 'ppc'")
if [ -z "$PPC_SCHEMA" ]; then
  echo "  note: ppc extension not installed: ppc_faces checks skipped; using a stand-in ppc.culture_code"
  if [ -z "$(q "SELECT to_regclass('ppc.culture_code')")" ]; then
    "${PSQL[@]}" -c "CREATE SCHEMA IF NOT EXISTS ppc;
      CREATE TABLE ppc.culture_code(code text PRIMARY KEY,
        kind text NOT NULL CHECK (kind IN ('road','rail','water','other')), description text)" \
      -f "$REPO/sql/install/15-culture-seed.sql" || bad "seed ppc.culture_code"
  fi
fi
check "seed list has road, rail and water codes" \
  "SELECT count(DISTINCT kind) FILTER (WHERE kind IN ('road','rail','water')) = 3 AND bool_and(code ~ '^[0-9]+\$') FROM ppc.culture_code"
check "seed: 41 road, 44 rail, 85 and 89 water" \
  "SELECT count(*) = 4 FROM ppc.culture_code WHERE (code, kind) IN (('41','road'),('44','rail'),('85','water'),('89','water'))"

load() {  # load <dataset> <schema suffix>
  local t; t=$(now)
  echo "== load $1"
  if "$LOAD" "$1" "${P}$2" 2>&1 | sed 's/^/   /'; then ok "load $1 ($(secs "$t") s)"
  else bad "load $1" "loader failed"; return 1; fi
}

# common contract checks for a loaded schema: contract <schema suffix> <srid>
contract() {
  local s=${P}$1 srid=$2
  check "$1: parcels.parcel_id is the primary key" \
    "SELECT EXISTS (SELECT 1 FROM pg_index i WHERE i.indrelid = '$s.parcels'::regclass AND i.indisprimary
       AND (SELECT array_agg(attname::text) FROM pg_attribute WHERE attrelid = i.indrelid AND attnum = ANY(i.indkey)) = ARRAY['parcel_id'])"
  check "$1: parcels columns/types per contract" \
    "SELECT (SELECT format_type(atttypid, atttypmod) FROM pg_attribute WHERE attrelid = '$s.parcels'::regclass AND attname = 'parcel_id') = 'text'
       AND (SELECT format_type(atttypid, atttypmod) FROM pg_attribute WHERE attrelid = '$s.parcels'::regclass AND attname = 'culture_code') = 'text'
       AND (SELECT format_type(atttypid, atttypmod) FROM pg_attribute WHERE attrelid = '$s.parcels'::regclass AND attname = 'postcode') = 'text[]'
       AND (SELECT format_type(atttypid, atttypmod) FROM pg_attribute WHERE attrelid = '$s.parcels'::regclass AND attname = 'geom') = 'geometry(Point,$srid)'"
  check "$1: edges(edge_id bigint PK, geom) with SRID $srid, all (multi)linestrings" \
    "SELECT (SELECT format_type(atttypid, atttypmod) FROM pg_attribute WHERE attrelid = '$s.edges'::regclass AND attname = 'edge_id') = 'bigint'
       AND bool_and(ST_SRID(geom) = $srid AND GeometryType(geom) IN ('LINESTRING','MULTILINESTRING')) AND count(*) > 0
       AND count(*) = count(DISTINCT edge_id) FROM $s.edges"
  check "$1: culture codes are known AKR codes (or NULL)" \
    "SELECT count(*) = 0 FROM $s.parcels p WHERE p.culture_code IS NOT NULL
       AND NOT EXISTS (SELECT 1 FROM ppc.culture_code c WHERE c.code = p.culture_code)"
  check "$1: edges meet only at their end points (each boundary once, fully noded)" \
    "SELECT count(*) = 0 FROM $s.edges a JOIN $s.edges b ON a.edge_id < b.edge_id AND ST_Intersects(a.geom, b.geom)
       WHERE ST_Relate(a.geom, b.geom, '1********')
          OR NOT ST_IsEmpty(ST_Difference(ST_Intersection(a.geom, b.geom),
                 ST_Collect(ARRAY[ST_StartPoint(a.geom), ST_EndPoint(a.geom), ST_StartPoint(b.geom), ST_EndPoint(b.geom)])))"
  fact "$1: parcels / edges / faces of the edges" \
    "SELECT (SELECT count(*) FROM $s.parcels) || ' / ' || (SELECT count(*) FROM $s.edges) || ' / ' ||
            (SELECT count(*) FROM ST_Dump((SELECT ST_Polygonize(geom) FROM $s.edges)))"
}

faces() {  # faces <schema suffix>
  local s=${P}$1 t; t=$(now)
  if [ -z "$PPC_SCHEMA" ]; then echo "  skip ppc_faces on $1 (ppc extension not installed)"; return; fi
  local out
  if out=$(q "CREATE TEMP TABLE f AS SELECT * FROM $PPC_SCHEMA.ppc_faces('$s.edges', '$s.parcels');
              SELECT count(*) || ' ' || count(DISTINCT parcel_id) || ' ' || (SELECT count(*) FROM $s.parcels) FROM f" 2>&1); then
    local n located total; read -r n located total <<<"$(echo "$out" | tail -n1)"
    echo "  ..   $1: ppc_faces: $n faces, $located of $total parcels located ($(awk -v a="$located" -v b="$total" 'BEGIN{printf "%.1f", (b ? 100*a/b : 0)}')%), $(secs "$t") s"
    if [ "${n:-0}" -gt 0 ] 2>/dev/null; then ok "$1: ppc_faces returns faces"; else bad "$1: ppc_faces returns faces" "$out"; fi
  else
    bad "$1: ppc_faces runs without error" "$out"
  fi
}

# M2-M4 on a loaded dataset: the invariants of the skeleton issue and the
# acceptance tests of the map issue. pipeline <schema suffix> [shuffle]
pipeline() {
  local s=${P}$1 t; t=$(now)
  if [ -z "$PPC_SCHEMA" ]; then echo "  skip ppc_build_map on $1 (ppc extension not installed)"; return; fi
  local X="SET search_path = $PPC_SCHEMA, $PG_SCHEMA;" map="realdata_$1"
  local out pc="$s.parcels"
  # A dataset without any postcode (the BGT) makes no postal code map (a
  # build without one is an ERROR): its parcels other than road, rail and
  # water get pseudo-postcodes, one per 300 m cell of a grid.
  if [ "$(q "SELECT count(*) FROM $s.parcels WHERE postcode IS NOT NULL")" = 0 ]; then
    pc="$s.parcels_pseudo"
    q "DROP TABLE IF EXISTS $pc; CREATE TABLE $pc AS
         SELECT p.parcel_id, p.geom, p.culture_code,
                CASE WHEN coalesce(k.kind, 'other') = 'other'
                     THEN ARRAY['G' || floor(ST_X(p.geom) / 300)::int || '_' || floor(ST_Y(p.geom) / 300)::int] END AS postcode
         FROM $s.parcels p LEFT JOIN ppc.culture_code k ON k.code = p.culture_code;
       ALTER TABLE $pc ADD PRIMARY KEY (parcel_id)" >/dev/null
    echo "  ..   $1: no postcodes in the data: pseudo-postcodes of a 300 m grid for the map checks ($pc)"
  fi
  if ! out=$(q "$X SELECT count(*) FROM ppc_build_map('$s.edges', '$pc', '$map')" 2>&1); then
    bad "$1: ppc_build_map runs without error" "$out"; return
  fi
  ok "$1: ppc_build_map runs ($(secs "$t") s, $out regions)"
  fact "$1: stage seconds (L1 L2 S2 S2.5 M3 M4, build before storing)" \
    "SELECT concat_ws(' ', round((stats->>'seconds_L1')::numeric, 2), round((stats->>'seconds_L2')::numeric, 2),
            round((stats->>'seconds_S2')::numeric, 2), round((stats->>'seconds_S25')::numeric, 2),
            round((stats->>'seconds_M3')::numeric, 2), round((stats->>'seconds_M4')::numeric, 2),
            round((stats->>'seconds_build')::numeric, 2)) FROM ppc.map WHERE name = '$map'"
  fact "$1: S2.5 in place (1) or by a sweep (0) / largest splits x edges of a face in place" \
    "SELECT concat_ws(' / ', stats->>'split_in_place', coalesce(stats->>'S25_max_split_cost', '-')) FROM ppc.map WHERE name = '$map'"
  fact "$1: faces / infrastructure faces / parts / branches / regions / disjoint regions / Q" \
    "SELECT concat_ws(' / ', stats->>'faces', stats->>'infrastructure_faces', stats->>'infrastructure_parts', stats->>'branches',
            stats->>'regions', stats->>'regions_with_several_parts', round(q::numeric, 4)) FROM ppc.map WHERE name = '$map'"
  check "$1: M2 lost no infrastructure face and split no boundary edge" \
    "SELECT (stats->>'faces_skipped')::int = 0 AND (stats->>'boundary_edges_split')::int = 0
       AND NOT EXISTS (SELECT 1 FROM ppc.map_anomaly a WHERE a.map = '$map' AND a.kind IN ('face_without_source', 'skeleton_touches_boundary'))
       FROM ppc.map WHERE name = '$map'"
  # (faces without parcel split like roads, gap_area, are not counted here)
  check "$1: every part of an infrastructure face has positive area and the parts tile their faces" \
    "SELECT bool_and(area > 0) AND abs(sum(area) - (SELECT sum(f.area) FROM $PPC_SCHEMA.ppc_faces('$s.edges', '$s.parcels') f WHERE f.is_infrastructure AND f.parcel_id IS NOT NULL))
              < 1e-6 * sum(area) FROM ppc.map_face WHERE map = '$map' AND origin = 'infrastructure'"
  # one test per face on the collected skeleton: a face of Cambridge has thousands of holes
  # (a skeleton ending at the middle of a cut lies on the edge in the local
  # grid, and can be one ulp outside it in global coordinates: 1 um allowed)
  check "$1: the skeleton (and every branch) lies inside its face" \
    "$X SELECT count(*) = 0 FROM (SELECT source_face_id, ST_Collect(geom) AS g FROM ppc_skeletonize('$s.edges', '$s.parcels')
       WHERE kind IN ('skeleton', 'branch') GROUP BY 1) k JOIN ppc_faces('$s.edges', '$s.parcels') f
       ON f.face_id = k.source_face_id WHERE NOT ST_CoveredBy(k.g, f.geom) AND ST_Length(ST_Difference(k.g, f.geom)) > 1e-6"
  check "$1: regions are valid and form a planar partition of the faces" \
    "SELECT bool_and(ST_IsValid(geom)) AND abs(sum(area) - ST_Area(ST_Union(geom))) < 1e-6 * sum(area)
       AND abs(sum(area) - (SELECT sum(area) FROM ppc.map_face WHERE map = '$map')) < 1e-6 * sum(area)
       FROM ppc.map_region WHERE map = '$map'"
  check "$1: every addressed parcel lies wholly in one region of its own postcode(s)" \
    "SELECT count(*) = 0 FROM ppc.map_face f WHERE f.map = '$map' AND f.origin = 'addressed' AND NOT EXISTS (
       SELECT 1 FROM ppc.map_region r WHERE r.map = '$map' AND r.postcodes = f.postcodes AND ST_CoveredBy(f.geom, r.geom))"
  check "$1: ppc_locate at every located parcel point returns its face's postcode(s)" \
    "$X SELECT count(*) = 0 FROM ppc.map_face f JOIN $pc p USING (parcel_id)
       WHERE f.map = '$map' AND f.origin IN ('addressed', 'unaddressed') AND (ppc_locate(p.geom, '$map')).postcodes IS DISTINCT FROM f.postcodes"
  check "$1: ppc_locate_many at every parcel point and every region vertex agrees with ppc_postcode" \
    "$X WITH pts AS (SELECT row_number() OVER () AS i, g FROM (SELECT geom AS g FROM $s.parcels
                       UNION ALL SELECT (ST_DumpPoints(geom)).geom FROM ppc.map_region WHERE map = '$map') x),
          got AS (SELECT * FROM ppc_locate_many((SELECT array_agg(g ORDER BY i) FROM pts), '$map'))
       SELECT count(*) = 0 FROM pts JOIN got ON got.ord = pts.i WHERE got.postcode IS DISTINCT FROM ppc_postcode(pts.g, '$map')"
  if ! out=$(q "$X SELECT count(*) FROM ppc_build_map('$s.edges', '$pc', '${map}_split', split_multi => true)" 2>&1); then
    bad "$1: ppc_build_map(split_multi => true) runs without error" "$out"
  else
    fact "$1: split_multi: faces with several postcodes split / parts / failed" \
      "SELECT concat_ws(' / ', stats->>'split_faces', stats->>'split_parts', stats->>'split_failed') FROM ppc.map WHERE name = '${map}_split'"
    check "$1: split_multi: no region with several postcodes, a valid planar partition" \
      "SELECT count(*) FILTER (WHERE cardinality(postcodes) > 1) = 0 AND bool_and(ST_IsValid(geom))
         AND abs(sum(area) - ST_Area(ST_Union(geom))) < 1e-6 * sum(area) FROM ppc.map_region WHERE map = '${map}_split'"
  fi
  if [ "${2:-}" = shuffle ]; then
    q "CREATE TABLE $s.edges_shuffled AS SELECT * FROM $s.edges ORDER BY md5(edge_id::text);
       CREATE TABLE $s.parcels_shuffled AS SELECT * FROM $pc ORDER BY md5(parcel_id)" >/dev/null
    q "$X SELECT count(*) FROM ppc_build_map('$s.edges_shuffled', '$s.parcels_shuffled', '${map}_shuffled')" >/dev/null
    check "$1: shuffled input rows give byte-identical regions" \
      "SELECT (SELECT md5(string_agg(coalesce(postcode, '') || ST_AsEWKB(geom)::text, '|' ORDER BY region_id)) FROM ppc.map_region WHERE map = '$map')
            = (SELECT md5(string_agg(coalesce(postcode, '') || ST_AsEWKB(geom)::text, '|' ORDER BY region_id)) FROM ppc.map_region WHERE map = '${map}_shuffled')"
  fi
  echo "   $1 pipeline checks: $(secs "$t") s"
}

# The partitioned build (issue 17) in 4 cells (the quadrants of the
# parcels' box): the stored map is the serial map (pipeline), table for
# table, every row byte for byte.
# partitioned <schema suffix>
partitioned() {
  local s=${P}$1 t; t=$(now)
  if [ -z "$PPC_SCHEMA" ]; then return; fi
  local X="SET search_path = $PPC_SCHEMA, $PG_SCHEMA;" map="realdata_$1" pc="$s.parcels" out
  [ "$(q "SELECT to_regclass('$s.parcels_pseudo') IS NOT NULL")" = t ] && pc="$s.parcels_pseudo"
  q "DROP TABLE IF EXISTS $s.parcels_cells;
     CREATE TABLE $s.parcels_cells AS
       SELECT p.*, coalesce((ST_X(p.geom) > (e.x0 + e.x1) / 2)::int + 2 * (ST_Y(p.geom) > (e.y0 + e.y1) / 2)::int, 0) AS cell
         FROM $pc p, (SELECT ST_XMin(b) x0, ST_XMax(b) x1, ST_YMin(b) y0, ST_YMax(b) y1
                        FROM (SELECT ST_Extent(geom)::geometry b FROM $pc) x) e" >/dev/null
  if ! out=$(q "$X SELECT count(*) FROM ppc_partition_map('$s.edges', '$s.parcels_cells', 'cell', '${map}_part')" 2>&1); then
    bad "$1: ppc_partition_map in 4 cells runs without error" "$out"; return
  fi
  ok "$1: ppc_partition_map in 4 cells runs ($(secs "$t") s, $out regions)"
  local rows="SELECT concat_ws(' ',
    (SELECT md5(string_agg(concat_ws('|', face_id, parcel_id, source_face_id, origin, postcodes, iteration, q, area, region_id, ST_AsEWKB(geom)), ',' ORDER BY face_id)) FROM ppc.map_face WHERE map = :'m'),
    (SELECT md5(string_agg(concat_ws('|', edge_id, left_face, right_face, kind, ST_AsEWKB(geom)), ',' ORDER BY edge_id)) FROM ppc.map_edge WHERE map = :'m'),
    (SELECT md5(string_agg(concat_ws('|', region_id, postcode, n_faces, n_addressed, n_assigned, n_parts, q, area, ST_AsEWKB(geom)), ',' ORDER BY region_id)) FROM ppc.map_region WHERE map = :'m'),
    (SELECT md5(string_agg(x, ',' ORDER BY x)) FROM (SELECT concat_ws('|', kind, parcel_id, face_id, detail, ST_AsEWKB(geom)) x FROM ppc.map_anomaly WHERE map = :'m') a),
    (SELECT q FROM ppc.map WHERE name = :'m'))"
  local a b
  a=$(echo "$rows" | "${PSQL[@]}" -At -v m="$map" 2>&1)
  b=$(echo "$rows" | "${PSQL[@]}" -At -v m="${map}_part" 2>&1)
  if [ -n "$a" ] && [ "$a" = "$b" ]; then
    ok "$1: the partitioned map is the serial map: faces, edges, regions, anomalies byte for byte, and Q"
  else
    bad "$1: the partitioned map is the serial map: faces, edges, regions, anomalies byte for byte, and Q" "serial $a, partitioned $b"
  fi
  fact "$1: rows of the partitioned map (faces / edges / regions / anomalies)" \
    "SELECT concat_ws(' / ', (SELECT count(*) FROM ppc.map_face WHERE map = '${map}_part'), (SELECT count(*) FROM ppc.map_edge WHERE map = '${map}_part'),
            (SELECT count(*) FROM ppc.map_region WHERE map = '${map}_part'), (SELECT count(*) FROM ppc.map_anomaly WHERE map = '${map}_part'))"
}

# The map with a territory (issue 16): the city boundary as extent must be
# tiled without gap and without a face lacking a postcode.
# territory <schema suffix> <boundary geojson>
territory() {
  local s=${P}$1 t; t=$(now)
  if [ -z "$PPC_SCHEMA" ]; then return; fi
  local X="SET search_path = $PPC_SCHEMA, $PG_SCHEMA;" map="realdata_${1}_extent"
  local srid; srid=$(q "SELECT ST_SRID(geom) FROM $s.edges LIMIT 1")
  python3 - "$2" "$s" "$srid" >"$TMPDIR_RD/boundary.sql" <<'PY' || { bad "$1: reading the boundary $2"; return; }
import json, sys
g = [f['geometry'] for f in json.load(open(sys.argv[1]))['features']]
print("DROP TABLE IF EXISTS %s.boundary; CREATE TABLE %s.boundary AS SELECT ST_Multi(ST_UnaryUnion(ST_Collect("
      "ST_Transform(ST_SetSRID(ST_GeomFromGeoJSON(g), 4326), %s)))) AS geom FROM unnest(ARRAY[%s]) g;"
      % (sys.argv[2], sys.argv[2], sys.argv[3], ", ".join("$j$%s$j$" % json.dumps(x) for x in g)))
PY
  "${PSQL[@]}" >/dev/null -f "$TMPDIR_RD/boundary.sql" || { bad "$1: loading the boundary"; return; }
  local out
  if ! out=$(q "$X SELECT count(*) FROM ppc_build_map('$s.edges', '$s.parcels', '$map', extent => (SELECT geom FROM $s.boundary))" 2>&1); then
    bad "$1: ppc_build_map(extent => the city boundary) runs without error" "$out"; return
  fi
  ok "$1: ppc_build_map(extent => the city boundary) runs ($(secs "$t") s, $out regions)"
  q "$X DROP TABLE IF EXISTS $s.validate_extent; CREATE TABLE $s.validate_extent AS SELECT * FROM ppc_validate('$map')" >/dev/null
  check "$1, extent: no gap against the (snapped) extent the map keeps" "SELECT n = 0 FROM $s.validate_extent WHERE kind = 'gap'"
  check "$1, extent: nothing outside it" "SELECT n = 0 FROM $s.validate_extent WHERE kind = 'outside_extent'"
  check "$1, extent: no face without postcode" "SELECT n = 0 FROM $s.validate_extent WHERE kind = 'no_postcode'"
  check "$1, extent: no overlap" "SELECT n = 0 FROM $s.validate_extent WHERE kind = 'overlap'"
  check "$1, extent: 2000 random points of the boundary all get a postcode" \
    "$X SELECT count(*) = 0 FROM ST_Dump(ST_GeneratePoints((SELECT geom FROM $s.boundary), 2000, 16)) d WHERE ppc_postcode(d.geom, '$map') IS NULL"
  fact "$1, extent: against the unsnapped boundary (gap, outside_extent: n, m2)" \
    "$X SELECT string_agg(kind || ' ' || n || ', ' || round(area::numeric, 3), '; ') FROM ppc_validate('$map', extent => (SELECT geom FROM $s.boundary)) WHERE kind IN ('gap', 'outside_extent')"
}

# ------------------------------------------------------------------ Cambridge
if load cambridge cambridge; then
  C=${P}cambridge
  contract cambridge 26986
  check "cambridge: 13116 source polygons" "SELECT $(rep cambridge raw_polygons)::int = 13116"
  check "cambridge: invalid polygons found and repaired (30..40)" "SELECT $(rep cambridge invalid_polygons_repaired)::int BETWEEN 30 AND 40"
  check "cambridge: every non-empty source polygon has a parcel (1 source polygon is empty)" \
    "SELECT count(DISTINCT src_id) = 13116 - $(rep cambridge empty_source_polygons)::int AND $(rep cambridge empty_source_polygons)::int = 1 FROM $C.parcel_polygons"
  check "cambridge: at least 12000 parcels with a postal code" "SELECT count(*) >= 12000 FROM $C.parcels WHERE postcode IS NOT NULL"
  check "cambridge: postal codes are Cambridge/nearby 5-digit ZIPs" "SELECT bool_and(pc ~ '^0[0-9]{4}\$') FROM $C.parcels, unnest(postcode) pc"
  check "cambridge: range match rate >= 90%" "SELECT $(rep cambridge range_match_rate_pct)::numeric >= 90"
  check "cambridge: ROAD -> 41, RR -> 44, infrastructure without postal code" \
    "SELECT bool_and(culture_code = CASE ml WHEN 'ROAD' THEN '41' ELSE '44' END AND postcode IS NULL) AND count(*) >= 8
       FROM $C.parcels WHERE ml IN ('ROAD','RR')"
  check "cambridge: location points inside their own polygon" \
    "SELECT count(*) = 0 FROM $C.parcels p JOIN $C.parcel_polygons g USING (parcel_id) WHERE NOT ST_Intersects(g.geom, p.geom)"
  check "cambridge: overlaps detected (> 0) and counted" "SELECT $(rep cambridge overlaps)::int > 0"
  fact "cambridge: match rate (range / incl. nearest side) %" "SELECT $(rep cambridge range_match_rate_pct) || ' / ' || $(rep cambridge total_match_rate_pct)"
  fact "cambridge: repaired / gaps (area) / overlaps (area)" \
    "SELECT $(rep cambridge invalid_polygons_repaired) || ' / ' || $(rep cambridge gaps) || ' (' || $(rep cambridge gap_area_m2) || ' m2) / ' || $(rep cambridge overlaps) || ' (' || $(rep cambridge overlap_area_m2) || ' m2)'"
  fact "cambridge: ZIPs" "SELECT string_agg(z || ':' || n, ' ') FROM (SELECT pc z, count(*) n FROM $C.parcels, unnest(postcode) pc GROUP BY 1 ORDER BY 1) s"
  faces cambridge
  pipeline cambridge shuffle
  partitioned cambridge
  territory cambridge "${PPC_SHARED_DATA:-$REPO/../shared/data}/cambridge/BOUNDARY_CityBoundary.geojson"
fi

# ------------------------------------------------------------------ LKI / AKR
if load lki-akr lki_akr; then
  L=${P}lki_akr
  contract lki_akr 28992
  check "lki-akr: 51 LKI polygons, 496 AKR records (202 ground parcels)" \
    "SELECT $(rep lki_akr lki_polygons)::int = 51 AND $(rep lki_akr akr_records)::int = 496 AND $(rep lki_akr akr_ground_parcels)::int = 202"
  check "lki-akr: all AKR culture codes of the sample are in the seed list" \
    "SELECT count(*) = 0 FROM $L.akr_object a WHERE a.culture_code IS NOT NULL AND NOT EXISTS (SELECT 1 FROM ppc.culture_code c WHERE c.code = a.culture_code)"
  check "lki-akr: AKR descriptions agree with the seed list" \
    "SELECT count(*) = 0 FROM $L.akr_object a JOIN ppc.culture_code c ON c.code = a.culture_code WHERE c.description <> a.culture_description"
  check "lki-akr: mismatch reported (samples cover different places: 0 matched, 202 without polygon, 51 polygons without AKR)" \
    "SELECT $(rep lki_akr parcels_matched)::int = 0 AND $(rep lki_akr parcels_without_polygon)::int = 202 AND $(rep lki_akr polygons_without_akr_record)::int = 51"
  check "lki-akr: parcel ids look like ASD25AD00767G0000" "SELECT bool_and(parcel_id ~ '^[A-Z]{3}[0-9]{2}[A-Z]{1,2}[0-9]{5}[A-Z][0-9]{4}\$') FROM $L.parcels"
  check "lki-akr: infrastructure parcels (41/44/85/89) present" "SELECT count(*) > 50 FROM $L.parcels WHERE culture_code IN ('41','44','85','89')"
  faces lki_akr
fi

# ------------------------------------------------------------------ BGT
if load bgt bgt; then
  B=${P}bgt
  contract bgt 28992
  check "bgt: history present in the source, only current ground-level surfaces loaded" \
    "SELECT $(rep bgt 'objects_ended (eindRegistratie set)')::int > 0
        AND (SELECT count(*) FROM $B.parcel_polygons) = (SELECT count(*) FROM $B.bgt_object
              WHERE eindregistratie IS NULL AND coalesce(hoogteligging, 0) = 0 AND ST_Dimension(geom) = 2)"
  check "bgt: > 4000 surfaces, > 1000 road (41), > 300 water (89)" \
    "SELECT count(*) > 4000 AND count(*) FILTER (WHERE culture_code = '41') > 1000 AND count(*) FILTER (WHERE culture_code = '89') > 300 FROM $B.parcels"
  check "bgt: every surface class mapped as documented" \
    "SELECT bool_and(CASE WHEN bgt_class IN ('wegdeel','ondersteunendwegdeel') THEN culture_code IN ('41','44')
                          WHEN bgt_class IN ('waterdeel','ondersteunendwaterdeel') THEN culture_code = '89'
                          ELSE culture_code IS NULL END) FROM $B.parcels"
  check "bgt: buildings (pand) loaded as polygons" \
    "SELECT count(*) > 1000 AND bool_and(GeometryType(geom) IN ('POLYGON','MULTIPOLYGON')) FROM $B.buildings"
  check "bgt: arcs linearized (no curve types left)" "SELECT bool_and(NOT ST_HasArc(geom)) FROM $B.parcel_polygons"
  fact "bgt: repaired / gaps (area) / overlaps (area)" \
    "SELECT $(rep bgt invalid_polygons_repaired) || ' / ' || $(rep bgt gaps) || ' (' || $(rep bgt gap_area_m2) || ' m2) / ' || $(rep bgt overlaps) || ' (' || $(rep bgt overlap_area_m2) || ' m2)'"
  faces bgt
  pipeline bgt
  partitioned bgt
fi

# ------------------------------------------------------------------ DKK + BAG
if load dkk dkk; then
  D=${P}dkk
  contract dkk 28992
  check "dkk: 11 parcels, label points inside their polygons" \
    "SELECT count(*) = 11 AND bool_and(label_inside) FROM $D.parcels"
  check "dkk: parcels carry no postcode (DKK has none)" "SELECT bool_and(postcode IS NULL) FROM $D.parcels"
  check "dkk: no gaps or overlaps between the 11 parcels" "SELECT $(rep dkk gaps)::int = 0 AND $(rep dkk overlaps)::int = 0"
  faces dkk
fi
if load bag bag; then
  A=${P}bag
  check "bag: 1903 current addresses with postcode" "SELECT count(*) = 1903 FROM $A.addresses"
  check "bag: postcodes well formed, almost all in 1013" \
    "SELECT bool_and(postcode ~ '^[1-9][0-9]{3}[A-Z]{2}\$') AND count(*) FILTER (WHERE postcode LIKE '1013%') >= 1900 FROM $A.addresses"
  check "bag: addresses(id, postcode, geom Point 28992)" \
    "SELECT (SELECT format_type(atttypid, atttypmod) FROM pg_attribute WHERE attrelid = '$A.addresses'::regclass AND attname = 'geom') = 'geometry(Point,28992)'"
fi

# ------------------------------------------------------------------ synthetic: helper + join
echo "== synthetic town (helper + postcode join)"
S=${P}synth
t=$(now)
if "${PSQL[@]}" -c "SET client_min_messages = warning; DROP SCHEMA IF EXISTS $S CASCADE; CREATE SCHEMA $S;
  CREATE TABLE $S.poly(parcel_id text PRIMARY KEY, geom geometry(Polygon, 28992));
  INSERT INTO $S.poly VALUES
    ('A', ST_MakeEnvelope(0, 0, 10, 10, 28992)),
    ('B', ST_MakeEnvelope(10, 0, 20, 9, 28992)),        -- leaves a 10 m2 gap under C
    ('C', ST_MakeEnvelope(0, 10, 20, 20, 28992)),
    ('F', ST_MakeEnvelope(20, 0, 30, 20, 28992)),
    ('D', ST_MakeEnvelope(12, -1, 14, 1, 28992)),       -- overlaps B by 2 m2
    ('E', ST_MakeEnvelope(0, -5, 10, 0.0004, 28992));   -- 0.4 mm sliver vs A: snapped away
  CREATE TABLE $S.parcels AS SELECT parcel_id, ST_PointOnSurface(geom)::geometry(Point, 28992) AS geom,
    NULL::text AS culture_code, NULL::text[] AS postcode FROM $S.poly;
  CREATE TABLE $S.addresses(id text, postcode text, geom geometry(Point, 28992));
  INSERT INTO $S.addresses VALUES ('1', '1234AB', ST_SetSRID(ST_MakePoint(5, 5), 28992)),
    ('2', '1234AB', ST_SetSRID(ST_MakePoint(6, 6), 28992)), ('3', '1234AC', ST_SetSRID(ST_MakePoint(7, 7), 28992)),
    ('4', '1234AD', ST_SetSRID(ST_MakePoint(15, 15), 28992)), ('5', '9999ZZ', ST_SetSRID(ST_MakePoint(50, 50), 28992));"; then
  H=${PPC_SCHEMA:-${P}cambridge}   # without the extension the loaders put the helper into their schema
  SP="SET search_path = $H, $PG_SCHEMA;"
  check "helper: gap of 10 m2 and overlap of 2 m2 found, sliver snapped away" \
    "$SP SELECT count(*) = 2 AND count(*) FILTER (WHERE kind = 'gap' AND abs(area - 10) < 1e-6) = 1
            AND count(*) FILTER (WHERE kind = 'overlap' AND abs(area - 2) < 1e-6 AND n_polygons = 2) = 1
       FROM ppc_polygon_anomalies('$S.poly', 'geom', 0.001)"
  check "helper: exact noding (snap 0) reports the 0.4 mm sliver as an overlap" \
    "$SP SELECT count(*) FILTER (WHERE kind = 'overlap') = 2 FROM ppc_polygon_anomalies('$S.poly', 'geom', 0)"
  check "helper: shared boundary A|B appears in exactly one edge" \
    "$SP SELECT count(*) = 1 FROM ppc_edges_from_polygons('$S.poly') e
       WHERE ST_Covers(e.geom, ST_SetSRID(ST_MakeLine(ST_MakePoint(10, 0.5), ST_MakePoint(10, 8.5)), 28992))"
  check "helper: edges are node-to-node chains (polygonize gives 8 faces)" \
    "$SP SELECT count(*) = 8 FROM ST_Dump((SELECT ST_Polygonize(geom) FROM ppc_edges_from_polygons('$S.poly')))"
  check "helper: quoted identifiers (table and column names needing quotes) work" \
    "$SP CREATE TEMP TABLE \"Odd Name\" AS SELECT geom AS \"The Geom\" FROM $S.poly;
     SELECT count(*) > 0 FROM ppc_edges_from_polygons('\"Odd Name\"', 'The Geom')"
  if "$REPO/loaders/join_postcodes.sh" "$S.parcels" "$S.poly" "$S.addresses" | sed 's/^/   /'; then
    check "join: postcodes aggregated per parcel (A: 1234AB+1234AC, C: 1234AD, others NULL)" \
      "SELECT string_agg(parcel_id || '=' || coalesce(array_to_string(postcode, '+'), '-'), ' ' ORDER BY parcel_id)
              = 'A=1234AB+1234AC B=- C=1234AD D=- E=- F=-' FROM $S.parcels"
  else
    bad "join_postcodes.sh runs"
  fi
else
  bad "synthetic town setup"
fi
echo "   synthetic checks: $(secs "$t") s"
echo "   note: the join is tested on this hand-made town, not on the lead's generated towns"

echo "== total $(secs "$T0") s"
echo "$PASS passed, $FAIL failed"
[ "$FAIL" -eq 0 ]
