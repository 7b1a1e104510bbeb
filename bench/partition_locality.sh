#!/usr/bin/env bash
# How local the steps are (issue 17, national scale): builds a generated
# town once on all of its edges (the serial map) and then, per partition of
# its parcels (a k x k grid of the parcels' points), once on only the edges
# within a halo of H metres around the partition's parcels. A face of such a
# halo build is compared with the serial map's faces when its M1 face (the
# union of its parts) lies more than 1 m inside the halo box; the script
# prints how many of those are byte-identical (ST_AsBinary) to a serial face,
# for M1 faces and for the M2 parts of infrastructure faces separately.
#
# This measures what docs/partitioned.md's design must guarantee: an owned
# face is exact once everything it depends on lies inside the halo. It is an
# experiment, not a test: nothing here asserts.
#
#   bench/partition_locality.sh [prefix=town] [k=2] [halo metres ...=50 150 300]
#
# Needs the town's tables <prefix>_edges / <prefix>_parcels in the database
# of the libpq environment (test/gen: ppc_gentown) and the ppc extension.
# Leaves maps named _loc_* behind; they are dropped at the start of a run.
set -euo pipefail
prefix=${1:-town}
k=${2:-2}
shift $(( $# > 2 ? 2 : $# )) || true
halos=("$@")
[ ${#halos[@]} -gt 0 ] || halos=(50 150 300)
# PPC_LOC_ARGS: more arguments for both builds, e.g. ", gap_area => 0"
args=${PPC_LOC_ARGS:-}
# PPC_LOC_FRAME=0: the halo builds without the halo box as their extent
# (edges leaving the box then dangle there and are removed, which changes
# the degree of nodes inside)
frame=", extent => (SELECT b FROM _loc_box)"
[ "${PPC_LOC_FRAME:-1}" = 1 ] || frame=
PSQL=(psql -qXAt -v ON_ERROR_STOP=1)

"${PSQL[@]}" <<SQL >/dev/null
SET client_min_messages = warning;
SELECT ppc_drop_map(name) FROM ppc.map WHERE name LIKE '\_loc\_%';
DROP TABLE IF EXISTS _loc_part CASCADE;
-- the partitions: a k x k grid over the parcels' points
CREATE TABLE _loc_part AS
  WITH e AS (SELECT ST_XMin(x) x0, ST_YMin(x) y0, ST_XMax(x) x1, ST_YMax(x) y1
               FROM (SELECT ST_Extent(geom)::box2d x FROM ${prefix}_parcels) s)
  SELECT p.parcel_id,
         least($k - 1, floor((ST_X(p.geom) - e.x0) / (e.x1 - e.x0 + 1e-9) * $k))::int * $k
       + least($k - 1, floor((ST_Y(p.geom) - e.y0) / (e.y1 - e.y0 + 1e-9) * $k))::int AS part
    FROM ${prefix}_parcels p, e;
SELECT count(*) FROM ppc_build_map('${prefix}_edges', '${prefix}_parcels', '_loc_serial' $args);
SQL
serial=$("${PSQL[@]}" -c "SELECT face_table FROM ppc.map WHERE name = '_loc_serial'")
echo "halo_m  partition  edges  complete_faces  equal  complete_infra_parts  equal  with_complete_neighbours  equal"
for h in "${halos[@]}"; do
  for ((p = 0; p < k * k; ++p)); do
    "${PSQL[@]}" <<SQL >/dev/null
SET client_min_messages = warning;
DROP VIEW IF EXISTS _loc_e CASCADE;
DROP TABLE IF EXISTS _loc_box;
CREATE TABLE _loc_box AS
  SELECT ST_SetSRID(ST_Expand(ST_Extent(pa.geom), $h)::geometry, ST_SRID(min(pa.geom))) AS b
    FROM ${prefix}_parcels pa JOIN _loc_part USING (parcel_id) WHERE part = $p;
CREATE VIEW _loc_e AS SELECT e.* FROM ${prefix}_edges e, _loc_box WHERE e.geom && _loc_box.b;
SELECT count(*) FROM ppc_build_map('_loc_e', '${prefix}_parcels', '_loc_h' $args $frame);
SQL
    halo=$("${PSQL[@]}" -c "SELECT face_table FROM ppc.map WHERE name = '_loc_h'")
    "${PSQL[@]}" -F '  ' <<SQL
WITH b AS (SELECT ST_Expand(b, -1) AS inner_box FROM _loc_box),
m1 AS MATERIALIZED (SELECT source_face_id, ST_Union(geom) AS g, bool_or(origin = 'infrastructure') AS infra
                      FROM $halo GROUP BY 1),
cm AS MATERIALIZED (SELECT m1.*, m1.g @ b.inner_box AS complete FROM m1, b),
c AS (SELECT f.*, cm.infra,
             NOT EXISTS (SELECT 1 FROM cm n WHERE NOT n.complete AND n.g && cm.g AND ST_Intersects(n.g, cm.g)) AS ring
        FROM $halo f JOIN cm USING (source_face_id) WHERE cm.complete),
eq AS (SELECT c.infra, c.ring, EXISTS (SELECT 1 FROM $serial s WHERE s.geom && c.geom
                                        AND ST_AsBinary(s.geom) = ST_AsBinary(c.geom)) AS same FROM c)
SELECT $h, $p, (SELECT count(*) FROM _loc_e),
       count(*) FILTER (WHERE NOT infra), count(*) FILTER (WHERE NOT infra AND same),
       count(*) FILTER (WHERE infra), count(*) FILTER (WHERE infra AND same),
       count(*) FILTER (WHERE infra AND ring), count(*) FILTER (WHERE infra AND ring AND same)
  FROM eq;
SQL
    "${PSQL[@]}" -c "SET client_min_messages = warning; SELECT ppc_drop_map('_loc_h')" >/dev/null
  done
done
