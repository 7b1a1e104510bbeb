-- The messy fixture town (a river and a margin without parcels, gaps,
-- slivers, an unaddressed island; SRID 3035) built with its extent: the map
-- tiles the whole territory (issue 16).
BEGIN;
SELECT plan(15);
SET LOCAL ppc.report_timings = off;
SET LOCAL client_min_messages = warning;

SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('messy_edges', 'messy_parcels', 'messy',
                                                      extent => (SELECT geom FROM messy_extent))$$,
                'the messy town with its extent');
CREATE TEMP TABLE v AS SELECT * FROM ppc_validate('messy');
SELECT is((SELECT n FROM v WHERE kind = 'gap'), 0::bigint, 'no gap against the extent');
SELECT is((SELECT n FROM v WHERE kind = 'outside_extent'), 0::bigint, 'nothing outside it');
SELECT is((SELECT n FROM v WHERE kind = 'overlap'), 0::bigint, 'no overlap');
SELECT is((SELECT n FROM v WHERE kind = 'no_postcode'), 0::bigint, 'no face without postcode');
SELECT is((SELECT n FROM v WHERE kind = 'addressed_cut'), 0::bigint, 'no addressed parcel cut');
SELECT is((SELECT count(*) FROM ST_Dump(ST_GeneratePoints((SELECT geom FROM messy_extent), 500, 16)) d
           WHERE ppc_postcode(d.geom, 'messy') IS NULL), 0::bigint,
          '500 random points of the extent all get a postcode');
SELECT ok((SELECT count(DISTINCT r.postcode) FROM ppc.map_region r, messy_features f
           WHERE r.map = 'messy' AND f.kind = 'river' AND ST_Area(ST_Intersection(r.geom, f.geom)) > 100) >= 4,
          'the river without parcels is split among the postcodes along it');
SELECT is((SELECT count(*) FROM ppc.map_face m JOIN messy_parcels p ON p.parcel_id = m.parcel_id
           JOIN messy_features f ON f.kind = 'island' AND ST_Intersects(f.geom, p.geom)
           WHERE m.map = 'messy' AND m.postcodes IS NULL), 0::bigint, 'the unaddressed island gets postcodes');
SELECT is((SELECT count(*) FROM messy_features f WHERE f.kind IN ('gap', 'sliver')
           AND ppc_postcode(ST_PointOnSurface(f.geom), 'messy') IS NULL), 0::bigint, 'gaps and slivers are covered');
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('messy_edges', 'messy_parcels', 'messy_no_extent')$$, 'and without it');
-- the rows' geometries are written by ppc itself (src/pg/gserialized.c):
-- byte for byte what PostGIS makes of the same EWKB
SELECT is((SELECT count(*) FROM ppc.map_face WHERE map IN ('messy', 'messy_no_extent')
           AND geom::bytea IS DISTINCT FROM ST_GeomFromEWKB(ST_AsEWKB(geom))::bytea), 0::bigint,
          'face geometries are PostGIS''s serialization');
SELECT is((SELECT count(*) FROM ppc.map_edge WHERE map IN ('messy', 'messy_no_extent')
           AND geom::bytea IS DISTINCT FROM ST_GeomFromEWKB(ST_AsEWKB(geom))::bytea), 0::bigint,
          'edge geometries are PostGIS''s serialization');
SELECT is((SELECT count(*) FROM ppc.map_region WHERE map IN ('messy', 'messy_no_extent')
           AND geom::bytea IS DISTINCT FROM ST_GeomFromEWKB(ST_AsEWKB(geom))::bytea), 0::bigint,
          'region geometries are PostGIS''s serialization');
SELECT is((SELECT count(*) FROM ppc.map_anomaly WHERE map IN ('messy', 'messy_no_extent') AND geom IS NOT NULL
           AND geom::bytea IS DISTINCT FROM ST_GeomFromEWKB(ST_AsEWKB(geom))::bytea), 0::bigint,
          'anomaly geometries are PostGIS''s serialization');
SELECT * FROM finish();
ROLLBACK;
