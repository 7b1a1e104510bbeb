-- ppc_to_topology (issue 20 item 4): a stored map as a PostGIS topology
-- of PostGIS's own schema, which topology.ValidateTopology finds nothing
-- wrong with; its faces are the map's faces and its regions layer the
-- map's regions, geometry for geometry; bad input and other roles get
-- clear errors and leave nothing behind.
BEGIN;
SELECT plan(34);
SET LOCAL ppc.report_timings = off;
SET LOCAL client_min_messages = warning;

-- without postgis_topology
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'topo_town')$$, 'the town map');
SELECT throws_ok($$SELECT ppc_to_topology('topo_town', 'town_topo')$$, '0A000',
                 'ppc: ppc_to_topology needs the extension postgis_topology', 'postgis_topology missing: a clear error');
CREATE EXTENSION postgis_topology;

-- the town
SELECT current_setting('search_path') AS path_before \gset
CREATE TEMP TABLE made AS SELECT ppc_to_topology('topo_town', 'town_topo') AS id;
-- (topology.ValidateTopology sets search_path with a plain SET: without
-- care, ppc's own fixed search_path would outlive the call)
SELECT is(current_setting('search_path'), :'path_before', 'the caller''s search_path is as it was');
SELECT is((SELECT srid FROM topology.topology t JOIN made ON made.id = t.id WHERE t.name = 'town_topo'), 28992,
          'the town becomes a topology: its id, in topology.topology with the map''s SRID');
SELECT is((SELECT count(*) FROM town_topo.face WHERE face_id > 0), (SELECT count(*) FROM ppc_map_faces('topo_town')),
          'a face per map face');
SELECT is((SELECT count(*) FROM town_topo.edge), (SELECT count(*) FROM ppc_map_edges('topo_town')), 'an edge per map edge');
SELECT is((SELECT count(*) FROM town_topo.node),
          (SELECT count(*) FROM (SELECT ST_StartPoint(geom) p FROM ppc_map_edges('topo_town')
                                 UNION SELECT ST_EndPoint(geom) FROM ppc_map_edges('topo_town')) x),
          'a node at every distinct end of an edge');
SELECT is_empty($$SELECT * FROM topology.ValidateTopology('town_topo')$$, 'ValidateTopology finds nothing');
SELECT is_empty($$SELECT * FROM topology.ValidateTopologyRelation('town_topo')$$, 'ValidateTopologyRelation finds nothing');
SELECT is_empty($$SELECT f.face_id FROM ppc_map_faces('topo_town') f
                  WHERE NOT ST_Equals(topology.ST_GetFaceGeometry('town_topo', f.face_id), f.geom)$$,
                'every topology face is its map face (same id, same polygon)');
SELECT is_empty($$SELECT e.edge_id FROM ppc_map_edges('topo_town') e JOIN town_topo.edge t USING (edge_id)
                  WHERE NOT ST_OrderingEquals(t.geom, e.geom) OR t.left_face <> e.left_face OR t.right_face <> e.right_face$$,
                'every topology edge is its map edge: same points in the same order, same faces on each side');
SELECT is((SELECT count(*) FROM town_topo.regions), (SELECT count(*) FROM ppc_map_regions('topo_town')), 'a region per map region');
SELECT is_empty($$SELECT r.region_id FROM ppc_map_regions('topo_town') r LEFT JOIN town_topo.regions t USING (region_id)
                  WHERE t.region_id IS NULL OR t.postcode IS DISTINCT FROM r.postcode OR t.postcodes IS DISTINCT FROM r.postcodes
                     OR NOT ST_Equals(t.topogeom::geometry, r.geom)$$,
                'every TopoGeometry region is its map region: postcodes and polygon');
SELECT is((SELECT count(*) FROM town_topo.regions WHERE NOT ST_IsValid(topology.ST_Simplify(topogeom, 5))), 0::bigint,
          'topology.ST_Simplify works on the regions');
SELECT is((SELECT ARRAY[count(*), count(DISTINCT el)] FROM (SELECT topology.GetTopoGeomElements(topogeom) el FROM town_topo.regions) x),
          (SELECT ARRAY[count(*), count(*)] FROM ppc_map_faces('topo_town') WHERE region_id IS NOT NULL), 'each assigned face is in one region');
-- the layer keeps working as a topology: a TopoGeometry made by PostGIS
SELECT lives_ok($$INSERT INTO town_topo.regions (region_id, postcode, topogeom)
                  SELECT -1, 'edited', topology.CreateTopoGeom('town_topo', 3, layer_id, ARRAY[ARRAY[1, 3]]::topology.topoelementarray)
                  FROM topology.layer l JOIN topology.topology t ON t.id = l.topology_id
                  WHERE t.name = 'town_topo' AND l.table_name = 'regions'$$, 'PostGIS adds a TopoGeometry to the layer');

-- the messy town (SRID 3035, its extent, river and margin without parcels)
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('messy_edges', 'messy_parcels', 'topo_messy',
                                                      extent => (SELECT geom FROM messy_extent))$$, 'the messy map');
SELECT lives_ok($$SELECT ppc_to_topology('topo_messy', 'messy_topo')$$, 'the messy town becomes a topology');
SELECT is_empty($$SELECT * FROM topology.ValidateTopology('messy_topo')$$, 'ValidateTopology finds nothing in it');
SELECT is_empty($$SELECT r.region_id FROM ppc_map_regions('topo_messy') r JOIN messy_topo.regions t USING (region_id)
                  WHERE NOT ST_Equals(t.topogeom::geometry, r.geom)$$, 'its regions are the map''s');

-- bad input
SELECT throws_ok($$SELECT ppc_to_topology('topo_town', 'town_topo')$$, '42P06', NULL, 'an existing topology: refused');
SELECT throws_ok($$SELECT ppc_to_topology('topo_town', NULL)$$, '22023', NULL, 'a NULL name: refused');
SELECT throws_ok($$SELECT ppc_to_topology('topo_town', 'x', NULL)$$, '22023', NULL, 'validate NULL: refused');
SELECT throws_ok($$SELECT ppc_to_topology('no_such_map', 'x')$$, '42704', NULL, 'an unknown map: refused');
-- a map whose edges were edited by hand (untrusted rows)
CREATE TEMP TABLE edited AS SELECT ppc_map_table('topo_town', 'edges') AS t;
SELECT format('SELECT left_face AS lf1 FROM %s WHERE edge_id = 1', t) AS q FROM edited \gset
:q \gset
SELECT lives_ok(format('UPDATE %s SET left_face = 999999 WHERE edge_id = 1', t), 'an edge names a face that does not exist')
  FROM edited;
SELECT throws_ok($$SELECT ppc_to_topology('topo_town', 'bad_topo')$$, 'XX001', NULL, 'refused before anything is made');
SELECT ok(to_regnamespace('bad_topo') IS NULL AND NOT EXISTS (SELECT 1 FROM topology.topology WHERE name = 'bad_topo'),
          'and nothing is left');
SELECT lives_ok(format('UPDATE %s SET left_face = %s WHERE edge_id = 1; UPDATE %s SET left_face = right_face, right_face = left_face WHERE edge_id = 2',
                       t, :lf1, t), 'edge 1 mended, edge 2 with its sides swapped')
  FROM edited;
SELECT throws_like($$SELECT ppc_to_topology('topo_town', 'bad_topo')$$, '%is not valid%', 'ValidateTopology''s findings refuse it');
SELECT ok(to_regnamespace('bad_topo') IS NULL AND NOT EXISTS (SELECT 1 FROM topology.topology WHERE name = 'bad_topo'),
          'and nothing is left');

-- another role
CREATE ROLE regress_ppc_topo_bob;
GRANT USAGE ON SCHEMA topology TO regress_ppc_topo_bob;
SET LOCAL ROLE regress_ppc_topo_bob;
SELECT throws_ok($$SELECT ppc_to_topology('topo_messy', 'bob_topo')$$, '42501', NULL,
                 'a role without INSERT on topology.topology: told what to grant');
RESET ROLE;
GRANT INSERT ON topology.topology TO regress_ppc_topo_bob;
GRANT USAGE ON SEQUENCE topology.topology_id_seq TO regress_ppc_topo_bob;
SELECT format('GRANT CREATE ON DATABASE %I TO regress_ppc_topo_bob', current_database()) AS g \gset
:g;
SET LOCAL ROLE regress_ppc_topo_bob;
SELECT throws_ok($$SELECT ppc_to_topology('topo_messy', 'bob_topo')$$, '42501', NULL,
                 'with those grants, still not another role''s map it may not read');
SELECT ok(to_regnamespace('bob_topo') IS NULL, 'and nothing is left');
RESET ROLE;
SELECT is((SELECT count(*) FROM messy_topo.edge), (SELECT count(*) FROM ppc_map_edges('topo_messy')),
          'the other role changed nothing');

SELECT * FROM finish();
ROLLBACK;
