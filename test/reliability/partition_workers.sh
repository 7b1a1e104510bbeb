#!/usr/bin/env bash
# Partitioned builds with workers (`make test` runs it; issue 17,
# docs/partitioned.md):
#
#   test/reliability/partition_workers.sh DATABASE
#
# `workers => N` builds the partitions in N sessions of their own (dblink
# connections as the caller's role) and stitches their rows here. Checked:
#   * the map (regions: geometry, postcodes, Q, area) with 1, 2 and 3
#     workers is the serial build's, and so are its stored faces and edges;
#   * a NOTICE per finished partition with an ETA;
#   * workers refuse what they cannot see: a temporary table, rows the
#     caller has not committed; dblink missing, and a bad worker count, are
#     clear errors; a non-superuser without a password gets dblink's error;
#   * after an error no worker connection is left open in the session.
# Needs the fixture town (test/fixtures.sh) and the dblink extension's
# files (contrib). Prints "ok N - ..." / "not ok N - ..." lines. libpq
# environment variables give the server.
set -uo pipefail
db=${1:?usage: partition_workers.sh DATABASE}
n=0
bad=0
ok() { n=$((n + 1)); echo "ok $n - $1"; }
notok() { n=$((n + 1)); bad=$((bad + 1)); echo "not ok $n - $1"; }
check() { if [ "$2" = "$3" ]; then ok "$1"; else notok "$1: got '$2', expected '$3'"; fi; }
q() { psql -qXAt -v ON_ERROR_STOP=1 -d "$db" "$@"; }
cleanup() {
  q -c "DROP TABLE IF EXISTS pw_parcels, pw_uncommitted; SELECT ppc_drop_map('pw_serial', if_exists => true), ppc_drop_map('pw_part', if_exists => true)" >/dev/null 2>&1
  q -c "SELECT ppc_drop_map('pw_alice', if_exists => true)" -c "REVOKE CREATE ON SCHEMA public FROM regress_ppc_pw_alice" >/dev/null 2>&1
  q -c "DROP OWNED BY regress_ppc_pw_alice; DROP ROLE IF EXISTS regress_ppc_pw_alice" >/dev/null 2>&1
}
trap cleanup EXIT
cleanup
regions="md5(string_agg(md5(ST_AsBinary(geom)::text || postcodes::text || q || area || n_faces || n_parts), '' ORDER BY region_id)) || ' ' || count(*)"
# a stored map's faces and edges, every column
rows() {
  echo "SELECT (SELECT md5(string_agg(concat_ws('|', face_id, parcel_id, source_face_id, origin, postcodes, iteration, q, area, region_id, ST_AsEWKB(geom)), ',' ORDER BY face_id)) FROM ppc_map_faces('$1'))
            || ' ' || (SELECT md5(string_agg(concat_ws('|', edge_id, left_face, right_face, kind, ST_AsEWKB(geom)), ',' ORDER BY edge_id)) FROM ppc_map_edges('$1'))"
}

q -c "CREATE EXTENSION IF NOT EXISTS dblink" >/dev/null
# 7 irregular cells (as in test/pgtap/16_partition.sql), committed
q -c "CREATE TABLE pw_parcels AS
  SELECT p.*, (SELECT s.i FROM (SELECT i, ST_SetSRID(ST_Point(ST_XMin(e.b) + (ST_XMax(e.b) - ST_XMin(e.b)) * ((i * 0.618034) % 1),
                                                            ST_YMin(e.b) + (ST_YMax(e.b) - ST_YMin(e.b)) * ((i * 0.414214 + 0.1) % 1)),
                                                   ST_SRID(p.geom)) AS c FROM generate_series(1, 7) i) s
                ORDER BY s.c <-> p.geom, s.i LIMIT 1)::text AS cell
    FROM town_parcels p, (SELECT ST_Extent(geom)::geometry AS b FROM town_parcels) e" >/dev/null
serial=$(q -c "SET client_min_messages = warning" -c "SELECT $regions FROM ppc_build_map('town_edges', 'pw_parcels', 'pw_serial')")
case "$serial" in
  *" 353") ok "the serial map: 353 regions" ;;
  *) notok "the serial map: got '$serial'" ;;
esac
parts=$(q -c "SELECT count(DISTINCT cell) FROM pw_parcels")
for w in 1 2 3; do
  got=$(q -c "SET client_min_messages = warning" \
          -c "SELECT $regions FROM ppc_partition_map('town_edges', 'pw_parcels', 'cell', 'pw_part', workers => $w)")
  check "workers => $w: the serial map's regions" "$got" "$serial"
done
check "workers => 3: the serial map's stored faces and edges" "$(q -c "$(rows pw_part)")" "$(q -c "$(rows pw_serial)")"
notices=$(psql -qXAt -d "$db" -c "SELECT count(*) FROM ppc_partition_faces('town_edges', 'pw_parcels', 'cell', workers => 2)" 2>&1 |
  grep -cE "NOTICE:  ppc: partition [0-9]+ \([0-9]+ of $parts\) built: .* ETA [0-9.]+ s\)")
check "a NOTICE with an ETA per finished partition" "$notices" "$parts"

err() { psql -qXAt -d "$db" -c "SET client_min_messages = warning" "$@" 2>&1 | grep -E '^ERROR' | head -1; }
e=$(err -c "CREATE TEMP TABLE pw_temp AS SELECT * FROM pw_parcels" \
        -c "SELECT count(*) FROM ppc_partition_map('town_edges', 'pw_temp', 'cell', workers => 2)")
check "a temporary table is refused" "$e" "ERROR:  ppc: workers cannot read temporary tables"
e=$(err -c "BEGIN" -c "INSERT INTO pw_parcels SELECT * FROM pw_parcels WHERE cell = '3' LIMIT 1" \
        -c "SELECT count(*) FROM ppc_partition_map('town_edges', 'pw_parcels', 'cell', workers => 2)")
case "$e" in
  "ERROR:  ppc: a worker sees "*" parcels of partition '3', the caller "*) ok "uncommitted rows are refused" ;;
  *) notok "uncommitted rows are refused: got '$e'" ;;
esac
left=$(psql -qXAt -d "$db" -c "SET client_min_messages = warning" \
  -c "SELECT count(*) FROM ppc_partition_map('town_edges', 'pw_temp_missing', 'cell', workers => 2)" \
  -c "CREATE TEMP TABLE pw_temp AS SELECT * FROM pw_parcels" \
  -c "SELECT count(*) FROM ppc_partition_map('town_edges', 'pw_temp', 'cell', workers => 2)" \
  -c "BEGIN" -c "INSERT INTO pw_parcels SELECT * FROM pw_parcels WHERE cell = '3' LIMIT 1" \
  -c "SELECT count(*) FROM ppc_partition_map('town_edges', 'pw_parcels', 'cell', workers => 2)" -c "ROLLBACK" \
  -c "SELECT coalesce(cardinality(dblink_get_connections()), 0)" 2>/dev/null | tail -1)
check "no worker connection is left open after the errors" "$left" "0"
e=$(err -c "SELECT count(*) FROM ppc_partition_map('town_edges', 'pw_parcels', 'cell', workers => 0)")
check "workers => 0" "$e" "ERROR:  ppc: workers must be 1 to 64, got 0"
q -c "CREATE ROLE regress_ppc_pw_alice LOGIN; GRANT SELECT ON town_edges, pw_parcels TO regress_ppc_pw_alice;
      GRANT CREATE ON SCHEMA public TO regress_ppc_pw_alice" >/dev/null
e=$(PGUSER=regress_ppc_pw_alice err -c "SELECT count(*) FROM ppc_partition_map('town_edges', 'pw_parcels', 'cell', 'pw_alice', workers => 2)")
case "$e" in
  *"password is required"*) ok "a non-superuser without a password: dblink's error" ;;
  *) notok "a non-superuser without a password: got '$e'" ;;
esac
got=$(PGUSER=regress_ppc_pw_alice q -c "SET client_min_messages = warning" \
        -c "SELECT $regions FROM ppc_partition_map('town_edges', 'pw_parcels', 'cell', 'pw_alice')")
check "and with workers => 1 the serial map" "$got" "$serial"
e=$(PGUSER=regress_ppc_pw_alice err -c "SELECT count(*) FROM ppc_partition_map('town_edges', 'pw_parcels', 'cell', 'pw_part')")
check "another role's map name is refused" "$e" "ERROR:  ppc: map \"pw_part\" belongs to role $(q -c "SELECT current_user")"
q -c "DROP EXTENSION dblink" >/dev/null
e=$(err -c "SELECT count(*) FROM ppc_partition_map('town_edges', 'pw_parcels', 'cell', workers => 2)")
check "without dblink" "$e" "ERROR:  ppc: workers => 2 needs the extension dblink"
[ "$bad" -eq 0 ]
