-- M2 invariants on a generated town: the skeleton of a face lies inside the
-- face, is connected, the parts tile the face, no face is lost; and its
-- distance to the true street centrelines.
BEGIN;
SET LOCAL ppc.report_timings = off;
SET LOCAL client_min_messages = warning;
SELECT plan(9);

CREATE TEMP TABLE f AS SELECT * FROM ppc_faces('town_edges', 'town_parcels');
CREATE TEMP TABLE s AS SELECT * FROM ppc_skeletonize('town_edges', 'town_parcels');

SELECT ok((SELECT count(*) > 0 FROM s WHERE kind = 'skeleton'), 'there are skeleton segments');
-- (a skeleton ending at the midpoint of a cut, exactly on the edge in the
-- local grid, can lie one ulp outside the face in global coordinates: 1 um)
SELECT is((SELECT count(*) FROM s JOIN f ON f.face_id = s.source_face_id
           WHERE s.kind IN ('skeleton', 'branch') AND ST_Length(ST_Difference(s.geom, f.geom)) > 1e-6), 0::bigint,
          'every skeleton segment and branch lies inside its face');
SELECT is((SELECT count(*) FROM s JOIN f ON f.face_id = s.source_face_id
           WHERE s.kind = 'skeleton' AND NOT f.is_infrastructure), 0::bigint, 'only infrastructure faces are skeletonized');
SELECT is((SELECT count(*) FROM (
             SELECT source_face_id, count(*) AS parts
             FROM (SELECT source_face_id, unnest(ST_ClusterIntersecting(geom)) AS g
                   FROM s WHERE kind IN ('skeleton', 'branch') GROUP BY source_face_id) c
             GROUP BY source_face_id) x WHERE parts > 1), 0::bigint,
          'the skeleton of every face is connected');
SELECT is((SELECT count(*) FROM f WHERE is_infrastructure AND NOT EXISTS
             (SELECT 1 FROM s WHERE s.kind = 'part' AND s.source_face_id = f.face_id)), 0::bigint,
          'no infrastructure face is lost');
SELECT ok((SELECT bool_and(ST_IsValid(geom) AND ST_Area(geom) > 0) FROM s WHERE kind = 'part'),
          'every part is a valid polygon of positive area');
SELECT ok((SELECT abs(sum(ST_Area(geom)) - (SELECT sum(area) FROM f WHERE is_infrastructure)) < 1e-6 * sum(ST_Area(geom))
           FROM s WHERE kind = 'part'), 'the parts tile the infrastructure faces');
SELECT ok((SELECT abs(sum(ST_Area(geom)) - ST_Area(ST_Union(geom))) < 1e-6 * sum(ST_Area(geom))
           FROM s WHERE kind = 'part'), 'parts do not overlap');
-- Accuracy: the middle of the skeleton lies on the true centreline. Along
-- streets (1-triangles, away from the junctions) the median distance of
-- segment midpoints to the nearest true centreline is well under a metre.
SELECT cmp_ok((SELECT percentile_cont(0.5) WITHIN GROUP (ORDER BY d) FROM (
                 SELECT (SELECT min(ST_Distance(ST_LineInterpolatePoint(s.geom, 0.5), c.geom)) FROM town_centrelines c) AS d
                 FROM s WHERE s.kind = 'skeleton' AND s.triangle_type = 1) x), '<', 0.5::float8,
              'median distance of street skeleton to the true centreline < 0.5 m');

SELECT * FROM finish();
ROLLBACK;
