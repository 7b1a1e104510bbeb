-- Hardening (issue 15): stored rows are untrusted input, one role cannot
-- change another's maps or answers, degenerate builds keep the old map,
-- arguments at their extremes get clear errors before any work.
BEGIN;
SELECT plan(71);
SET LOCAL ppc.report_timings = off;
SET LOCAL client_min_messages = warning;
CREATE SCHEMA t_h;
SET LOCAL search_path = t_h, public;

CREATE ROLE regress_ppc_alice;
CREATE ROLE regress_ppc_bob;
GRANT USAGE, CREATE ON SCHEMA t_h TO regress_ppc_alice, regress_ppc_bob;
-- a map's regions table, for rows written by hand
CREATE FUNCTION t_h.rt(m text) RETURNS text LANGUAGE sql AS $$ SELECT ppc_map_table(m, 'regions')::text $$;
CREATE FUNCTION t_h.run(q text) RETURNS void LANGUAGE plpgsql AS $$ BEGIN EXECUTE q; END $$;
GRANT SELECT ON public.small_edges, public.small_parcels TO regress_ppc_alice, regress_ppc_bob;
-- a point inside each region of alice's map, to look up
CREATE TABLE t_h.probe(region_id integer, postcode text, p geometry);
GRANT SELECT ON t_h.probe TO regress_ppc_alice, regress_ppc_bob;

SET LOCAL ROLE regress_ppc_alice;
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', 'alice')$$,
                'alice builds a map');
-- and lets bob read it, as one lets another role read a table
SELECT t_h.run(format('GRANT SELECT ON %s, %s TO regress_ppc_bob', ppc_map_table('alice', 'regions'),
                      ppc_map_table('alice', 'faces')));
RESET ROLE;
INSERT INTO t_h.probe SELECT g.region_id, g.postcode, ST_PointOnSurface(g.geom) FROM ppc.map_region g
WHERE g.map = 'alice' AND g.postcode IS NOT NULL;
SELECT is((SELECT c.relowner::regrole::text FROM ppc.map m JOIN pg_class c ON c.oid = m.region_table WHERE m.name = 'alice'),
          'regress_ppc_alice', 'the map''s tables belong to the role that built it');

-- ---- crash 1: a region_id at the top of int4, written by hand ----
SELECT t_h.run(format('INSERT INTO %s(region_id, postcode, postcodes, n_faces, n_addressed, n_assigned, n_parts, q, area, geom)
  SELECT 2147483647, ''HUGE1'', ''{HUGE1}'', 1, 1, 0, 1, 1, 1, ST_Translate(g.geom, 100000, 0)
  FROM %s g WHERE g.region_id = (SELECT min(region_id) FROM t_h.probe)', t_h.rt('alice'), t_h.rt('alice')));
SET LOCAL ROLE regress_ppc_bob;
SELECT results_eq(
  $$SELECT l.postcode, l.region_id FROM ppc_locate_many(ARRAY[(SELECT ST_Translate(p, 100000, 0) FROM t_h.probe
                                                              ORDER BY region_id LIMIT 1)], 'alice') l$$,
  $$VALUES ('HUGE1'::text, 2147483647)$$,
  'region_id 2147483647 written by hand: answered, no crash');
SELECT is((SELECT count(*) FROM t_h.probe t JOIN ppc_locate_many((SELECT array_agg(p ORDER BY region_id) FROM t_h.probe), 'alice') l
           ON l.ord = (SELECT count(*) FROM t_h.probe u WHERE u.region_id <= t.region_id)
           WHERE l.region_id = t.region_id AND l.postcode = t.postcode),
          (SELECT count(*) FROM t_h.probe), 'and every other region still answers right');
RESET ROLE;
-- other hostile region rows: an id below 1, another SRID, an overlong postcode
SELECT t_h.run(format('INSERT INTO %s(region_id, postcode, n_faces, n_addressed, n_assigned, n_parts, q, area, geom)
  VALUES (-5, ''NEG'', 1, 1, 0, 1, 1, 1, ''SRID=28992;POLYGON((0 0,1 0,1 1,0 0))'')', t_h.rt('alice')));
SET LOCAL ROLE regress_ppc_bob;
SELECT throws_ok($$SELECT * FROM ppc_locate_many(ARRAY['SRID=28992;POINT(0 0)'::geometry], 'alice')$$, 'XX001',
                 'ppc: map "t_h.alice": a row of its regions table has region_id -5, not > 0', 'a region_id below 1: a clear error');
RESET ROLE;
SELECT throws_ok(format($$UPDATE %s SET region_id = 2147483646, geom = 'SRID=3857;POLYGON((0 0,1 0,1 1,0 0))' WHERE region_id = -5$$,
                        t_h.rt('alice')), '22023', NULL, 'a region in another SRID cannot even be written (the column''s SRID)');
-- the owner may change the column's type; the lookups still check every row's SRID
SELECT t_h.run(format('ALTER TABLE %s ALTER COLUMN geom TYPE geometry', t_h.rt('alice')));
SELECT t_h.run(format($$UPDATE %s SET region_id = 2147483646, geom = 'SRID=3857;POLYGON((0 0,1 0,1 1,0 0))' WHERE region_id = -5$$,
                      t_h.rt('alice')));
SET LOCAL ROLE regress_ppc_bob;
SELECT throws_ok($$SELECT * FROM ppc_locate_many(ARRAY['SRID=28992;POINT(0 0)'::geometry], 'alice')$$, 'XX001',
                 'ppc: map "t_h.alice": region 2147483646 is in SRID 3857, the map in SRID 28992', 'a region in another SRID: a clear error');
RESET ROLE;
SELECT t_h.run(format($$UPDATE %s SET geom = 'SRID=28992;POLYGON((0 0,1 0,1 1,0 0))', postcode = repeat('x', 3000)
                        WHERE region_id = 2147483646$$, t_h.rt('alice')));
SET LOCAL ROLE regress_ppc_bob;
SELECT throws_ok($$SELECT * FROM ppc_locate_many(ARRAY['SRID=28992;POINT(0 0)'::geometry], 'alice')$$, 'XX001',
                 NULL, 'an overlong postcode: a clear error');
RESET ROLE;
SELECT t_h.run(format('UPDATE %s SET region_id = 2147483645 WHERE region_id = 2147483647', t_h.rt('alice')));
SELECT throws_ok(format($$UPDATE %s SET region_id = 2147483645, postcode = 'DUP' WHERE region_id = 2147483646$$, t_h.rt('alice')),
                 '23505', NULL, 'a duplicate region_id cannot even be written (primary key)');
SELECT t_h.run(format('DELETE FROM %s WHERE region_id >= 2147483645', t_h.rt('alice')));

-- ---- crash 2: a ring of 92,801 points zig-zagging between two corners ----
SELECT t_h.run(format($$INSERT INTO %s(region_id, postcode, n_faces, n_addressed, n_assigned, n_parts, q, area, geom)
SELECT 2147483600, 'ZIGZAG', 1, 1, 0, 1, 1, 1,
       ST_SetSRID(ST_MakePolygon(ST_MakeLine(array_agg(CASE WHEN i %% 2 = 0 THEN ST_MakePoint(-50000, -50000)
                                                            ELSE ST_MakePoint(-40000, -40000 + (i %% 7)) END ORDER BY i))), 28992)
FROM generate_series(0, 92800) i$$, t_h.rt('alice')));
CREATE FUNCTION t_h.try_locate(map_name text) RETURNS text LANGUAGE plpgsql AS $$
BEGIN
  PERFORM count(*) FROM ppc_locate_many((SELECT array_agg(p) FROM t_h.probe), map_name);
  RETURN 'answered';
EXCEPTION WHEN OTHERS THEN RETURN SQLSTATE;
END $$;
SET LOCAL ROLE regress_ppc_bob;
SELECT ok(t_h.try_locate('alice') IN ('answered', '54000', '53200'),
          'a 92,801-point zig-zag ring written by hand: answered or a clear resource error, no crash');
SELECT is((SELECT count(*) FROM t_h.probe t JOIN ppc_locate_many((SELECT array_agg(p ORDER BY region_id) FROM t_h.probe), 'alice') l
           ON l.ord = (SELECT count(*) FROM t_h.probe u WHERE u.region_id <= t.region_id)
           WHERE l.region_id = t.region_id),
          (SELECT count(*) FROM t_h.probe), 'and the regions are still answered right');
RESET ROLE;
SELECT t_h.run(format('DELETE FROM %s WHERE region_id = 2147483600', t_h.rt('alice')));

-- ---- the locator cache sees rows changed by hand ----
SET LOCAL ROLE regress_ppc_bob;
SELECT is((SELECT l.postcode FROM ppc_locate_many(ARRAY[(SELECT p FROM t_h.probe ORDER BY region_id LIMIT 1)], 'alice') l),
          (SELECT postcode FROM t_h.probe ORDER BY region_id LIMIT 1), 'cached: the first region answers');
RESET ROLE;
CREATE TEMP TABLE before_delete AS SELECT rows_changed FROM ppc.map WHERE name = 'alice';
SELECT t_h.run(format('DELETE FROM %s WHERE region_id = (SELECT min(region_id) FROM t_h.probe)', t_h.rt('alice')));
SELECT is((SELECT m.rows_changed - b.rows_changed FROM ppc.map m, before_delete b WHERE m.name = 'alice'), 1::bigint,
          'the map row counts the statements that changed its regions by hand');
SET LOCAL ROLE regress_ppc_bob;
SELECT is((SELECT l.postcode FROM ppc_locate_many(ARRAY[(SELECT p FROM t_h.probe ORDER BY region_id LIMIT 1)], 'alice') l),
          NULL, 'after its rows were deleted by hand the cached locator is rebuilt: no answer');
RESET ROLE;

-- ---- a degenerate rebuild keeps the old map ----
CREATE TABLE t_h.open_edges(geom geometry);
INSERT INTO t_h.open_edges VALUES ('SRID=28992;LINESTRING(0 0,10 0,10 10)');
CREATE TABLE t_h.far_parcels AS SELECT parcel_id, ST_Translate(geom, 1e6, 0) AS geom, culture_code, postcode FROM public.small_parcels;
GRANT SELECT ON t_h.open_edges, t_h.far_parcels TO regress_ppc_alice;
SET LOCAL ROLE regress_ppc_alice;
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('t_h.open_edges', 'public.small_parcels', 'alice')$$, '22023',
                 'ppc: the edges enclose no face, so the map would have no region', 'edges that close no ring: an ERROR');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 't_h.far_parcels', 'alice')$$, '22023',
                 'ppc: no face of the map got a postcode, so the map would have no postcode region',
                 'every parcel outside the faces: an ERROR');
SELECT is(ppc_postcode((SELECT p FROM t_h.probe ORDER BY region_id DESC LIMIT 1), 'alice'),
          (SELECT postcode FROM t_h.probe ORDER BY region_id DESC LIMIT 1), 'and the old map still answers');
RESET ROLE;

-- ---- a rebuild makes new tables and keeps their GRANTs ----
CREATE TEMP TABLE old_tables AS SELECT face_table, region_table FROM ppc.map WHERE name = 'alice';
SET LOCAL ROLE regress_ppc_alice;
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', 'alice')$$,
                'alice rebuilds her map');
RESET ROLE;
SELECT ok((SELECT m.region_table <> o.region_table AND m.face_table <> o.face_table FROM ppc.map m, old_tables o
           WHERE m.name = 'alice'), 'into new tables');
SELECT is((SELECT count(*) FROM ppc.retired r, old_tables o WHERE r.relid IN (o.face_table, o.region_table)), 2::bigint,
          'the old ones are retired (dropped once no snapshot sees them)');
SET LOCAL ROLE regress_ppc_bob;
SELECT is(ppc_postcode((SELECT p FROM t_h.probe ORDER BY region_id DESC LIMIT 1), 'alice'),
          (SELECT postcode FROM t_h.probe ORDER BY region_id DESC LIMIT 1), 'bob still reads it: the GRANT went along');
SELECT is((SELECT count(*) FROM ppc.maps WHERE name = 'alice'), 1::bigint, 'and sees it in ppc.maps');
RESET ROLE;

-- ---- the lookups apply every rule of the tables: row security, column
-- privileges; and answer without the GiST index too ----
CREATE TEMP TABLE rls_probe AS SELECT region_id, postcode, p FROM t_h.probe ORDER BY region_id DESC LIMIT 1;
GRANT SELECT ON rls_probe TO regress_ppc_bob, regress_ppc_alice;
SET LOCAL ROLE regress_ppc_alice;
SELECT t_h.run(format('ALTER TABLE %s ENABLE ROW LEVEL SECURITY', t_h.rt('alice')));
SELECT t_h.run(format('CREATE POLICY hide_one ON %s FOR SELECT USING (region_id <> %s)', t_h.rt('alice'),
                      (SELECT region_id FROM rls_probe)));
RESET ROLE;
SET LOCAL ROLE regress_ppc_bob;
SELECT is(ppc_postcode((SELECT p FROM rls_probe), 'alice'), NULL, 'a row alice''s policy hides from bob is not answered');
RESET ROLE;
SET LOCAL ROLE regress_ppc_alice;
SELECT is(ppc_postcode((SELECT p FROM rls_probe), 'alice'), (SELECT postcode FROM rls_probe), 'but to alice');
SELECT t_h.run(format('ALTER TABLE %s DISABLE ROW LEVEL SECURITY', t_h.rt('alice')));
SELECT t_h.run(format('REVOKE SELECT ON %s FROM regress_ppc_bob', t_h.rt('alice')));
SELECT t_h.run(format('GRANT SELECT (region_id, postcode, geom) ON %s TO regress_ppc_bob', t_h.rt('alice')));
RESET ROLE;
SET LOCAL ROLE regress_ppc_bob;
SELECT is(ppc_postcode((SELECT p FROM rls_probe), 'alice'), (SELECT postcode FROM rls_probe),
          'column privileges on the columns a lookup reads are enough');
RESET ROLE;
SET LOCAL ROLE regress_ppc_alice;
SELECT t_h.run(format('GRANT SELECT ON %s TO regress_ppc_bob', t_h.rt('alice')));
SELECT t_h.run(format('DROP INDEX %s', (SELECT i.indexrelid::regclass FROM pg_index i JOIN pg_class c ON c.oid = i.indexrelid
                                         JOIN pg_am a ON a.oid = c.relam
                                         WHERE i.indrelid = ppc_map_table('alice', 'regions') AND a.amname = 'gist')));
RESET ROLE;
SET LOCAL ROLE regress_ppc_bob;
SELECT is(ppc_postcode((SELECT p FROM rls_probe), 'alice'), (SELECT postcode FROM rls_probe),
          'without its GiST index the map still answers (slower)');
RESET ROLE;
SET LOCAL ROLE regress_ppc_alice;
SELECT t_h.run(format('CREATE INDEX ON %s USING gist (geom)', t_h.rt('alice')));
RESET ROLE;

-- ---- another role cannot touch alice's map ----
SET LOCAL ROLE regress_ppc_bob;
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', 'alice')$$, '42501',
                 'ppc: map "alice" belongs to role regress_ppc_alice', 'bob cannot replace alice''s_map');
SELECT throws_ok($$SELECT ppc_drop_map('alice')$$, '42501', NULL, 'nor drop it');
SELECT throws_ok($$SELECT * FROM _ppc_store_map('t_h.alice', 28992, '', '', '{}', '{}', 1, NULL, NULL, NULL, NULL)$$,
                 '42501', NULL, 'nor overwrite it through the internal store');
SELECT throws_ok(format('DELETE FROM %s', t_h.rt('alice')), '42501', NULL, 'nor delete its rows (granted SELECT only)');
SELECT throws_ok(format('LOCK TABLE %s IN ACCESS EXCLUSIVE MODE', t_h.rt('alice')), '42501', NULL, 'nor lock its tables');
SELECT throws_ok(format('TRUNCATE %s', t_h.rt('alice')), '42501', NULL, 'nor truncate them');
SELECT throws_ok($$SELECT count(*) FROM ppc_voronoi_map('public.small_parcels', NULL, 'alice')$$, '42501', NULL,
                 'nor with a Voronoi map');
SELECT lives_ok($$SELECT * FROM _ppc_store_map('t_h.bob', 28992, '', '', '{}', '{}', 1, NULL, NULL, NULL, NULL)$$,
                'the internal store writes only the caller''s own map');
SELECT is((SELECT owner FROM ppc.maps WHERE name = 'bob'), 'regress_ppc_bob'::name, 'owned by the caller');
RESET ROLE;

-- ---- another role's maps change nothing of alice's answers ----
-- bob: a flood map of large overlapping regions, a map in another SRID
-- over the same area, and a map named like hers in a schema of his
CREATE SCHEMA t_bob AUTHORIZATION regress_ppc_bob;
CREATE TABLE t_h.alice_answers AS
  SELECT t.region_id, ppc_postcode(t.p, 'alice') AS pc, (ppc_locate(t.p, 'alice')).face_id AS face FROM t_h.probe t;
CREATE TABLE t_h.e_3857 AS SELECT ST_SetSRID(geom, 3857) AS geom FROM public.small_edges;
CREATE TABLE t_h.p_3857 AS SELECT parcel_id, ST_SetSRID(geom, 3857) AS geom, culture_code, postcode FROM public.small_parcels;
GRANT SELECT ON t_h.e_3857, t_h.p_3857 TO regress_ppc_bob;
GRANT SELECT ON t_h.alice_answers TO regress_ppc_alice;
SET LOCAL ROLE regress_ppc_bob;
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('t_h.e_3857', 't_h.p_3857', 't_bob.srid3857')$$,
                'bob builds a map in another SRID over the same coordinates');
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', 't_bob.alice')$$,
                'and a map named like alice''s in his own schema');
SELECT lives_ok($$SELECT _ppc_store_map('t_bob.flood', 28992, '', '', '{}', '{}', 1, NULL, NULL,
  ARRAY(SELECT ROW(i, 'FLOOD', '{FLOOD}', 1, 1, 0, 1, 1, 1,
                   ST_Multi(ST_Buffer(ST_MakePoint(i % 50, i / 50), 5000, 64)))::ppc.region_row
        FROM generate_series(1, 2000) i), NULL)$$, 'and a flood map of 2,000 large overlapping regions');
RESET ROLE;
SET LOCAL ROLE regress_ppc_alice;
SELECT is((SELECT count(*) FROM t_h.alice_answers a WHERE ppc_postcode((SELECT p FROM t_h.probe t WHERE t.region_id = a.region_id), 'alice')
                                                          IS NOT DISTINCT FROM a.pc
                                                      AND (ppc_locate((SELECT p FROM t_h.probe t WHERE t.region_id = a.region_id), 'alice')).face_id
                                                          IS NOT DISTINCT FROM a.face),
          (SELECT count(*) FROM t_h.alice_answers), 'alice''s answers are unchanged by bob''s maps');
SELECT is((SELECT count(*) FROM t_h.probe t JOIN ppc_locate_many((SELECT array_agg(p ORDER BY region_id) FROM t_h.probe), 'alice') l
           ON l.ord = (SELECT count(*) FROM t_h.probe u WHERE u.region_id <= t.region_id)
           JOIN t_h.alice_answers a ON a.region_id = t.region_id WHERE l.postcode IS NOT DISTINCT FROM a.pc),
          (SELECT count(*) FROM t_h.probe), 'also in batch');
SELECT is((SELECT schema FROM ppc.maps WHERE name = 'alice'), 't_h'::name,
          'alice sees only her own map of that name (bob''s schema is not hers to read)');
RESET ROLE;
SET LOCAL ROLE regress_ppc_bob;
SELECT throws_ok($$SELECT * FROM ppc_drop_map('t_h.alice')$$, '42501', NULL, 'bob cannot drop hers by its qualified name');
SET LOCAL search_path = t_bob, t_h, public;
SELECT is(ppc_map_table('alice', 'regions'), ppc_map_table('t_bob.alice', 'regions'),
          'for bob, with his schema first on search_path, ''alice'' is his own map');
SET LOCAL search_path = t_h, public;
RESET ROLE;

-- ---- an owner role that goes: as for its tables ----
CREATE ROLE regress_ppc_carol;
GRANT USAGE, CREATE ON SCHEMA t_h TO regress_ppc_carol;
GRANT SELECT ON public.small_edges, public.small_parcels TO regress_ppc_carol;
SET LOCAL ROLE regress_ppc_carol;
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', 'carol')$$,
                'carol builds a map');
RESET ROLE;
SELECT throws_ok($$DROP ROLE regress_ppc_carol$$, '2BP01', NULL, 'a role that owns a map cannot be dropped');
REASSIGN OWNED BY regress_ppc_carol TO regress_ppc_alice;
SELECT is((SELECT owner FROM ppc.maps WHERE name = 'carol'), 'regress_ppc_alice'::name, 'REASSIGN OWNED hands her maps over');
SET LOCAL ROLE regress_ppc_carol;
SELECT throws_ok($$SELECT ppc_drop_map('carol')$$, '42501', NULL, 'and she can no longer drop it');
RESET ROLE;
SELECT ok((SELECT ppc_postcode((SELECT p FROM t_h.probe ORDER BY region_id DESC LIMIT 1), 'carol')) IS NOT NULL,
          'it still answers');
SET LOCAL ROLE regress_ppc_carol;
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', 'carol2')$$,
                'carol builds another map');
RESET ROLE;
DROP OWNED BY regress_ppc_carol;
DROP ROLE regress_ppc_carol;
SELECT is((SELECT count(*) FROM ppc.maps WHERE name = 'carol2'), 0::bigint, 'DROP OWNED drops her map''s tables: the map is gone');
SELECT throws_ok($$SELECT ppc_postcode('SRID=28992;POINT(0 0)'::geometry, 'carol2')$$, '42704', NULL, 'and not found');
SELECT ok(EXISTS (SELECT 1 FROM ppc.map WHERE name = 'carol2'), 'its catalog row is still there');
SELECT ok(ppc_vacuum_maps() >= 0, 'ppc_vacuum_maps runs');
SELECT ok(NOT EXISTS (SELECT 1 FROM ppc.map WHERE name = 'carol2'),
          'and forgets the catalog row of a map whose tables were dropped');
SELECT is(ppc_drop_map('carol'), true, 'a superuser drops any map');

-- ---- arguments at their extremes: clear errors before any work ----
SET LOCAL ROLE regress_ppc_alice;
SELECT throws_ok(format($$SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', %L)$$, repeat('m', 300)),
                 '42622', NULL, 'a map name too long for an identifier');
SELECT throws_ok(format($$SELECT * FROM _ppc_store_map(%L, 28992, '', '', '{}', '{}', 1, NULL, NULL, NULL, NULL)$$, repeat('m', 300)),
                 '42622', NULL, 'also for the internal store');
SELECT throws_ok(format($$SELECT count(*) FROM ppc_voronoi_map('public.small_parcels', NULL, %L)$$, repeat('m', 300)),
                 '42622', NULL, 'and for a Voronoi map');
SELECT throws_ok(format($$SELECT ppc_drop_map(%L, if_exists => true)$$, repeat('m', 300)), '42622', NULL,
                 'no map has such a name to drop');
SELECT throws_ok($$SELECT ppc_drop_map('no_such_map')$$, '42704', 'ppc: there is no map "no_such_map"',
                 'dropping a map that does not exist: an error, as for DROP TABLE');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', 'x', snap => 1e-300)$$,
                 '22023', NULL, 'snap 1e-300');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', 'x', snap => 1e300)$$,
                 '22023', NULL, 'snap 1e300');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', 'x', arc_tolerance => 1e-300)$$,
                 '22023', NULL, 'arc_tolerance 1e-300 (below snap)');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', 'x', steiner_spacing => 1e-300)$$,
                 '22023', NULL, 'steiner_spacing 1e-300');
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', 'x', steiner_spacing => 1e300,
                                                      false2_max_area => 1e300, arc_tolerance => 1e300)$$,
                'steiner_spacing, false2_max_area and arc_tolerance 1e300 are just large');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', 'x', steiner_spacing => -1e-300)$$,
                 '22023', NULL, 'steiner_spacing below 0');
RESET ROLE;
CREATE TABLE t_h.p_long AS SELECT * FROM public.small_parcels;
UPDATE t_h.p_long SET postcode = ARRAY[repeat('9', 65)] WHERE parcel_id = (SELECT min(parcel_id) FROM t_h.p_long WHERE postcode IS NOT NULL);
CREATE TABLE t_h.p_many AS SELECT * FROM t_h.p_long;
UPDATE t_h.p_many SET postcode = (SELECT array_agg(lpad(i::text, 4, '0') || 'AB') FROM generate_series(1, 300) i)
WHERE parcel_id = (SELECT min(parcel_id) FROM t_h.p_long WHERE postcode IS NOT NULL);
CREATE TABLE t_h.e_unknown_srid AS SELECT ST_SetSRID(geom, 990001) AS geom FROM public.small_edges;
CREATE TABLE t_h.p_unknown_srid AS SELECT parcel_id, ST_SetSRID(geom, 990001) AS geom, culture_code, postcode FROM public.small_parcels;
CREATE TABLE t_h.p_cols AS SELECT * FROM public.small_parcels;
GRANT SELECT ON t_h.p_long, t_h.p_many, t_h.e_unknown_srid, t_h.p_unknown_srid TO regress_ppc_alice;
GRANT SELECT (parcel_id, geom, culture_code, postcode) ON t_h.p_cols TO regress_ppc_alice;
SET LOCAL ROLE regress_ppc_alice;
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 't_h.p_long', 'x')$$, '22023', NULL,
                 'a postcode of 65 characters');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 't_h.p_many', 'x')$$, '22023', NULL,
                 'a parcel with 300 postcodes');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('t_h.e_unknown_srid', 't_h.p_unknown_srid', 'x')$$, '22023',
                 'ppc: SRID 990001 is not in spatial_ref_sys', 'an SRID PostGIS does not know');
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 't_h.p_cols', 'cols')$$,
                'a caller with column privileges only builds');
SELECT is((SELECT count(*) FROM ppc.map_region WHERE map = 'cols'),
          (SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', 'full')),
          'the same map as with SELECT on the whole table');
RESET ROLE;

SELECT * FROM finish();
ROLLBACK;
