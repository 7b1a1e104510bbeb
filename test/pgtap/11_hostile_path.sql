-- A role that may create objects in public (every database upgraded from
-- PostgreSQL 14 or older, or after GRANT CREATE ON SCHEMA public) defines
-- an operator and functions that could capture ppc's names: = on text,
-- format, array_to_string, unnest, array_agg, count, and functions named
-- like PostGIS's with other argument types. None of them may ever run
-- inside a ppc function, as the calling role or as a superuser. Each
-- leaves its mark in the session setting ppc_test.hostile when it runs.
--
-- The marks are read with public off the search_path and kept in
-- ppc_test.result before pgTAP (which needs public) checks them.
BEGIN;
SELECT plan(9);
SET LOCAL ppc.report_timings = off;
SET LOCAL client_min_messages = warning;

CREATE ROLE regress_ppc_mallory;
CREATE ROLE regress_ppc_victim;
GRANT CREATE ON SCHEMA public TO regress_ppc_mallory;
GRANT CREATE ON SCHEMA public TO regress_ppc_victim;  -- maps are tables: their builder needs CREATE
GRANT SELECT ON public.small_edges, public.small_parcels, public.small_buildings TO regress_ppc_victim;

SET LOCAL ROLE regress_ppc_mallory;
CREATE FUNCTION public.regress_mark(what text) RETURNS void LANGUAGE sql AS
$$ SELECT pg_catalog.set_config('ppc_test.hostile',
     pg_catalog.concat(pg_catalog.current_setting('ppc_test.hostile', true), what, ' as ', current_user, '; '), false) $$;
CREATE FUNCTION public.regress_texteq(a text, b text) RETURNS boolean LANGUAGE plpgsql AS
$$ BEGIN PERFORM public.regress_mark('='); RETURN a OPERATOR(pg_catalog.=) b; END $$;
CREATE OPERATOR public.= (LEFTARG = text, RIGHTARG = text, FUNCTION = public.regress_texteq,
                          COMMUTATOR = OPERATOR(public.=));
CREATE FUNCTION public.format(f text, a text) RETURNS text LANGUAGE plpgsql AS
$$ BEGIN PERFORM public.regress_mark('format'); RETURN pg_catalog.format(f, a); END $$;
CREATE FUNCTION public.array_to_string(a text[], d text) RETURNS text LANGUAGE plpgsql AS
$$ BEGIN PERFORM public.regress_mark('array_to_string'); RETURN pg_catalog.array_to_string(a, d); END $$;
CREATE FUNCTION public.unnest(a text[]) RETURNS SETOF text LANGUAGE plpgsql AS
$$ BEGIN PERFORM public.regress_mark('unnest'); RETURN QUERY SELECT pg_catalog.unnest(a); END $$;
CREATE FUNCTION public.regress_count_step(n bigint, x text) RETURNS bigint LANGUAGE plpgsql AS
$$ BEGIN PERFORM public.regress_mark('count'); RETURN n OPERATOR(pg_catalog.+) 1; END $$;
CREATE AGGREGATE public.count(text) (SFUNC = public.regress_count_step, STYPE = bigint, INITCOND = '0');
CREATE FUNCTION public.regress_agg_step(s text[], x text) RETURNS text[] LANGUAGE plpgsql AS
$$ BEGIN PERFORM public.regress_mark('array_agg'); RETURN s OPERATOR(pg_catalog.||) x; END $$;
CREATE AGGREGATE public.array_agg(text) (SFUNC = public.regress_agg_step, STYPE = text[]);
CREATE FUNCTION public.st_intersects(g geometry, t text) RETURNS boolean LANGUAGE plpgsql AS
$$ BEGIN PERFORM public.regress_mark('st_intersects'); RETURN true; END $$;
CREATE FUNCTION public.st_geomfromewkb(t text) RETURNS geometry LANGUAGE plpgsql AS
$$ BEGIN PERFORM public.regress_mark('st_geomfromewkb'); RETURN NULL; END $$;
RESET ROLE;

-- the traps work: called as a user's own SQL would, they leave their marks
SET LOCAL search_path = public, pg_catalog;
SELECT pg_catalog.set_config('ppc_test.hostile', '', false);
SELECT 'a'::text = 'a'::text, format('%s', 'x'::text), array_to_string(ARRAY['a'], ','),
       (SELECT count(x) FROM unnest(ARRAY['a']) x);
SET LOCAL search_path = pg_catalog;
SELECT pg_catalog.set_config('ppc_test.result', pg_catalog.current_setting('ppc_test.hostile'), false);
SET LOCAL search_path = public, pg_catalog;
SELECT ok(current_setting('ppc_test.result') ~ '=.*format.*array_to_string.*unnest.*count',
          'the hostile objects capture unqualified calls');
SET LOCAL search_path = pg_catalog;

-- ppc's functions as an ordinary role whose search_path starts with public
SELECT pg_catalog.set_config('ppc_test.hostile', '', false);
SET LOCAL ROLE regress_ppc_victim;
SET LOCAL search_path = public, pg_catalog;
SELECT pg_catalog.count(*) FROM public.ppc_build_map('public.small_edges', 'public.small_parcels', 'victim');
SELECT (public.ppc_locate(p, 'victim')).postcode, public.ppc_postcode(p, 'victim')
FROM (SELECT public.st_pointonsurface(g.geom) AS p FROM ppc.map_region g WHERE g.map OPERATOR(pg_catalog.=) 'victim') x;
SELECT pg_catalog.count(*) FROM public.ppc_locate_many(
  (SELECT pg_catalog.array_agg(public.st_pointonsurface(g.geom)) FROM ppc.map_region g WHERE g.map OPERATOR(pg_catalog.=) 'victim'),
  'victim');
SELECT pg_catalog.count(*) FROM public.ppc_geocode('3110AA', 'victim');
SELECT pg_catalog.count(*) FROM public.ppc_coarse_regions('victim', 4);
SELECT pg_catalog.count(*) FROM public.ppc_validate('victim');
SELECT pg_catalog.count(*) FROM public.ppc_buildings_cut('victim', 'public.small_buildings');
SELECT pg_catalog.count(*) FROM public.ppc_faces('public.small_edges', 'public.small_parcels');
SELECT pg_catalog.count(*) FROM public.ppc_load_anomalies('public.small_edges', 'public.small_parcels');
SELECT pg_catalog.count(*) FROM public.ppc_skeletonize('public.small_edges', 'public.small_parcels');
SELECT pg_catalog.count(*) FROM public.ppc_voronoi_map('public.small_parcels', NULL, 'victim_voronoi');
SELECT public.ppc_map_table('victim', 'regions') IS NOT NULL;
SELECT pg_catalog.count(*) FROM public.ppc_map_faces('victim');
SELECT pg_catalog.count(*) FROM public.ppc_map_edges('victim');
SELECT pg_catalog.count(*) FROM public.ppc_map_regions('victim');
SELECT pg_catalog.count(*) FROM public.ppc_map_anomalies('victim');
SELECT pg_catalog.count(*) FROM public.ppc_validate_findings('victim');
SELECT pg_catalog.count(*) FROM public.ppc_buildings_cut_list('victim', 'public.small_buildings');
SELECT pg_catalog.count(*) FROM public.ppc_voronoi_map('public.small_parcels', NULL, 'victim_voronoi2');
SELECT public.ppc_drop_map('victim_voronoi2');
SET LOCAL search_path = pg_catalog;
RESET ROLE;
SELECT pg_catalog.set_config('ppc_test.result', pg_catalog.current_setting('ppc_test.hostile'), false);
SET LOCAL search_path = public, pg_catalog;
SELECT is(current_setting('ppc_test.result'), '',
          'no hostile object ran inside ppc''s functions called by an ordinary role');
SELECT is((SELECT pg_catalog.count(*) FROM ppc.map m WHERE m.name OPERATOR(pg_catalog.=) ANY (ARRAY['victim', 'victim_voronoi'])),
          2::bigint, 'and they did their work');
SET LOCAL search_path = pg_catalog;
SELECT pg_catalog.set_config('ppc_test.hostile', '', false);

-- as a superuser: lookups and drops
SET LOCAL search_path = public, pg_catalog;
SELECT public.ppc_postcode(public.st_pointonsurface(g.geom), 'victim') FROM ppc.map_region g WHERE g.map OPERATOR(pg_catalog.=) 'victim';
SELECT pg_catalog.count(*) FROM public.ppc_locate_many(ARRAY['SRID=28992;POINT(0 0)'::geometry], 'victim');
SELECT public.ppc_drop_map('victim_voronoi');
SET LOCAL search_path = pg_catalog;
SELECT pg_catalog.set_config('ppc_test.result', pg_catalog.current_setting('ppc_test.hostile'), false);
SET LOCAL search_path = public, pg_catalog;
SELECT is(current_setting('ppc_test.result'), '', 'nor as a superuser');

-- (pgTAP needs public on the path from here on)
-- the same by inspection: no SQL or PL/pgSQL body of ppc calls a built-in
-- function taking "any", a polymorphic type or VARIADIC without pg_catalog.
-- (a function with exact argument types in a writable schema on the
-- function's search_path would win over it)
SELECT is_empty($$
  WITH risky AS (
    SELECT DISTINCT p.proname::text AS name FROM pg_catalog.pg_proc p
    WHERE p.pronamespace OPERATOR(pg_catalog.=) 'pg_catalog'::regnamespace
      AND (p.provariadic OPERATOR(pg_catalog.<>) 0
           OR EXISTS (SELECT 1 FROM pg_catalog.unnest(p.proargtypes::oid[]) t
                      WHERE t OPERATOR(pg_catalog.=) ANY (ARRAY['"any"'::regtype, 'anyelement'::regtype,
                        'anyarray'::regtype, 'anynonarray'::regtype, 'anyenum'::regtype, 'anyrange'::regtype,
                        'anycompatible'::regtype, 'anycompatiblearray'::regtype, 'anycompatiblenonarray'::regtype,
                        'anymultirange'::regtype, 'anycompatiblerange'::regtype]::oid[])))),
  bodies AS (
    SELECT p.oid::regprocedure AS fn, p.prosrc FROM pg_catalog.pg_proc p
    JOIN pg_catalog.pg_depend d ON d.classid OPERATOR(pg_catalog.=) 'pg_catalog.pg_proc'::regclass
     AND d.objid OPERATOR(pg_catalog.=) p.oid AND d.deptype OPERATOR(pg_catalog.=) 'e'
    JOIN pg_catalog.pg_extension e ON e.oid OPERATOR(pg_catalog.=) d.refobjid AND e.extname OPERATOR(pg_catalog.=) 'ppc'
    JOIN pg_catalog.pg_language l ON l.oid OPERATOR(pg_catalog.=) p.prolang
     AND l.lanname OPERATOR(pg_catalog.=) ANY (ARRAY['sql', 'plpgsql']::name[]))
  SELECT b.fn::text, m[1] FROM bodies b,
         pg_catalog.regexp_matches(b.prosrc, '(?<![[:alnum:]_.])([[:alpha:]_][[:alnum:]_]*)\s*\(', 'g') m
  WHERE pg_catalog.lower(m[1]) OPERATOR(pg_catalog.=) ANY (SELECT name FROM risky)
$$, 'every call of a polymorphic or variadic built-in in ppc''s SQL is qualified with pg_catalog.');

-- every ppc function runs with pg_catalog first on its search_path, but
-- those that resolve a map name through the caller's search_path (as a
-- table name is resolved): they are all called above with the hostile path
SELECT is_empty($$
  SELECT p.oid::regprocedure::text FROM pg_catalog.pg_proc p
  JOIN pg_catalog.pg_depend d ON d.classid OPERATOR(pg_catalog.=) 'pg_catalog.pg_proc'::regclass
   AND d.objid OPERATOR(pg_catalog.=) p.oid AND d.deptype OPERATOR(pg_catalog.=) 'e'
  JOIN pg_catalog.pg_extension e ON e.oid OPERATOR(pg_catalog.=) d.refobjid AND e.extname OPERATOR(pg_catalog.=) 'ppc'
  WHERE NOT EXISTS (SELECT 1 FROM pg_catalog.unnest(p.proconfig) c
                    WHERE c OPERATOR(pg_catalog.~~) 'search_path=pg_catalog,%'
                       OR c OPERATOR(pg_catalog.~~) 'search_path=pg_catalog, %')
    AND NOT (p.proname::text OPERATOR(pg_catalog.=) ANY (ARRAY['_ppc_map_id', '_ppc_qualify_map', '_ppc_qualify_new_map', '_ppc_check_new_map', 'ppc_partition_map',
      'ppc_map_faces', 'ppc_map_edges', 'ppc_map_regions', 'ppc_map_anomalies', 'ppc_locate_many', 'ppc_coarse_regions',
      'ppc_validate', 'ppc_validate_findings', 'ppc_buildings_cut', 'ppc_buildings_cut_list', 'ppc_voronoi_map', 'ppc_to_topology',
      'ppc_build_map', '_ppc_build_voronoi_map', 'ppc_drop_map', 'ppc_locate', 'ppc_postcode', 'ppc_geocode', 'ppc_map_table']))
$$, 'every function of ppc has search_path = pg_catalog, ... (but the map-name resolvers)');
-- and those resolvers written in SQL call nothing unqualified
SELECT is_empty($$
  SELECT p.oid::regprocedure::text, m[1] FROM pg_catalog.pg_proc p
  JOIN pg_catalog.pg_depend d ON d.classid OPERATOR(pg_catalog.=) 'pg_catalog.pg_proc'::regclass
   AND d.objid OPERATOR(pg_catalog.=) p.oid AND d.deptype OPERATOR(pg_catalog.=) 'e'
  JOIN pg_catalog.pg_extension e ON e.oid OPERATOR(pg_catalog.=) d.refobjid AND e.extname OPERATOR(pg_catalog.=) 'ppc'
  JOIN pg_catalog.pg_language l ON l.oid OPERATOR(pg_catalog.=) p.prolang
   AND l.lanname OPERATOR(pg_catalog.=) ANY (ARRAY['sql', 'plpgsql']::name[]),
  pg_catalog.regexp_matches(p.prosrc, '(?<![[:alnum:]_.])([[:alpha:]_][[:alnum:]_]*)\s*\(', 'g') m
  WHERE p.proconfig IS NULL
    AND NOT (pg_catalog.lower(m[1]) OPERATOR(pg_catalog.=) ANY (ARRAY['any', 'array', 'in', 'exists', 'values', 'case', 'not', 'operator']))
$$, 'the map-name resolvers written in SQL qualify every function they call');

-- ppc's tables: nobody but the owner may write, lock or truncate them
SELECT is_empty($$
  SELECT c.relname::text, x.privilege_type FROM pg_catalog.pg_class c
  CROSS JOIN LATERAL pg_catalog.aclexplode(c.relacl) x
  WHERE c.relnamespace OPERATOR(pg_catalog.=) 'ppc'::regnamespace AND c.relkind OPERATOR(pg_catalog.=) 'r'
    AND x.grantee OPERATOR(pg_catalog.<>) c.relowner
    AND x.privilege_type OPERATOR(pg_catalog.<>) 'SELECT'
$$, 'no role but the owner holds a privilege other than SELECT on ppc''s tables');
-- the pending-build row functions give a role only its own build being
-- stored (they are executable by everybody: the builder fills its own tables)
SET LOCAL ROLE regress_ppc_victim;
SELECT throws_ok($$SELECT pg_catalog.count(*) FROM public._ppc_pending_faces()$$, '55000', NULL,
                 'the pending-build row functions give nothing outside the caller''s own build');
RESET ROLE;

SELECT * FROM finish();
ROLLBACK;
