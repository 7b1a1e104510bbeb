-- ppc 0.1.0 -> 0.2.0, the epilogue (sql/updates/README.md): runs after
-- 0.2.0's install script parts. Moves every map of 0.1.0 (now in schema
-- _ppc_update_0_1_0, see the prologue) into tables of its own, as
-- ppc_map_store (src/pg/owner.c) makes them, and drops the old tables.

-- The culture codes as the user left them (edits, additions, deletions),
-- in place of the seed rows.
DELETE FROM ppc.culture_code;
INSERT INTO ppc.culture_code(code, kind, description)
  SELECT o.code, o.kind, o.description FROM _ppc_update_0_1_0.culture_code o;

-- Each old map: four tables in the extension's schema (so an unqualified
-- name finds them through search_path, as it found the map before),
--   <name clipped to 28 bytes>_ppc<build number>_{faces,edges,regions,anomalies}
-- with the columns, primary keys, indexes, trigger, comments and geometry
-- typmods of ppc_map_store; owned by the map's owner, or by the
-- extension's owner when that role is gone (0.1.0 kept such maps, which
-- only a superuser could replace or drop). Every role could read every
-- map in 0.1.0: the tables are granted SELECT to PUBLIC so that this stays
-- so (their owner may revoke it). The map keeps its name (a name of more
-- than 63 bytes is clipped, with a WARNING: 0.2.0 names are identifiers;
-- a NOTICE would not be seen, PostgreSQL runs an extension's script with
-- client_min_messages at least WARNING);
-- a name that needs quotes, as 'town voronoi', is reached as
-- '"town voronoi"'. The tables are created here, inside the extension's
-- script, which makes them members of the extension: ALTER EXTENSION ...
-- DROP TABLE makes them ordinary tables again, and the catalog row's
-- trigger (_ppc_map_depends) then records their normal dependency on the
-- extension, as after a build.
DO $post$
DECLARE
  old record;
  ext_owner oid;
  nsp text := '@extschema@';
  pgis text;
  kinds text[] := ARRAY['faces', 'edges', 'regions', 'anomalies'];
  cols text[];
  src text[];
  v_name text;
  v_base text;
  v_owner oid;
  v_id bigint;
  t text[];
  q text[];
  n integer;
  k integer;
BEGIN
  SELECT e.extowner INTO ext_owner FROM pg_catalog.pg_extension e WHERE e.extname OPERATOR(pg_catalog.=) 'ppc';
  SELECT n.nspname INTO pgis FROM pg_catalog.pg_extension e JOIN pg_catalog.pg_namespace n ON n.oid OPERATOR(pg_catalog.=) e.extnamespace
  WHERE e.extname OPERATOR(pg_catalog.=) 'postgis';
  FOR old IN SELECT m.* FROM _ppc_update_0_1_0.map m ORDER BY m.built_at, m.name LOOP
    -- the name: at most 63 bytes, and not that of a map migrated before
    v_name := old.name;
    WHILE pg_catalog.octet_length(v_name) OPERATOR(pg_catalog.>) 63 LOOP
      v_name := pg_catalog.left(v_name, -1);
    END LOOP;
    n := 1;
    WHILE EXISTS (SELECT 1 FROM ppc.map m WHERE m.name OPERATOR(pg_catalog.=) v_name) LOOP
      n := n OPERATOR(pg_catalog.+) 1;
      v_name := old.name;
      WHILE pg_catalog.octet_length(v_name) OPERATOR(pg_catalog.>) 63 OPERATOR(pg_catalog.-) pg_catalog.octet_length('_' || n) LOOP
        v_name := pg_catalog.left(v_name, -1);
      END LOOP;
      v_name := v_name OPERATOR(pg_catalog.||) '_' OPERATOR(pg_catalog.||) n;
    END LOOP;
    IF v_name OPERATOR(pg_catalog.<>) old.name THEN
      RAISE WARNING 'ppc: map "%" is now named "%"', old.name, v_name
        USING DETAIL = 'Map names are identifiers of at most 63 bytes in ppc 0.2.0.',
              HINT = pg_catalog.format('Look it up as %L.', pg_catalog.quote_ident(v_name));
    END IF;
    v_owner := CASE WHEN EXISTS (SELECT 1 FROM pg_catalog.pg_roles r WHERE r.oid OPERATOR(pg_catalog.=) old.owner)
                    THEN old.owner ELSE ext_owner END;
    -- the build number and the tables' names (as ppc_map_store: the name
    -- clipped to 28 bytes; a number whose names are taken is skipped)
    v_base := v_name;
    WHILE pg_catalog.octet_length(v_base) OPERATOR(pg_catalog.>) 28 LOOP
      v_base := pg_catalog.left(v_base, -1);
    END LOOP;
    LOOP
      v_id := pg_catalog.nextval('ppc.map_id_seq');
      t := ARRAY[]::text[];
      q := ARRAY[]::text[];
      FOR k IN 1..4 LOOP
        t := t OPERATOR(pg_catalog.||) pg_catalog.format('%s_ppc%s_%s', v_base, v_id, kinds[k]);
        q := q OPERATOR(pg_catalog.||) pg_catalog.format('%I.%I', nsp, t[k]);
      END LOOP;
      EXIT WHEN NOT EXISTS (SELECT 1 FROM pg_catalog.unnest(q) x WHERE pg_catalog.to_regclass(x) IS NOT NULL);
    END LOOP;
    cols := ARRAY[
      pg_catalog.format('face_id integer NOT NULL, parcel_id text, source_face_id integer NOT NULL, '
                        'origin text NOT NULL CHECK (origin IN (''addressed'', ''unaddressed'', ''infrastructure'', ''no_parcel'')), '
                        'postcodes text[], iteration integer, q float8 NOT NULL, '
                        'area float8 NOT NULL, region_id integer, geom %I.geometry(Geometry,%s) NOT NULL', pgis, old.srid),
      pg_catalog.format('edge_id integer NOT NULL, left_face integer NOT NULL, right_face integer NOT NULL, '
                        'kind text NOT NULL CHECK (kind IN (''boundary'', ''skeleton'', ''split'')), '
                        'geom %I.geometry(Geometry,%s) NOT NULL', pgis, old.srid),
      pg_catalog.format('region_id integer NOT NULL, postcode text, postcodes text[], n_faces integer NOT NULL, '
                        'n_addressed integer NOT NULL, n_assigned integer NOT NULL, n_parts integer NOT NULL, '
                        'q float8 NOT NULL, area float8 NOT NULL, geom %I.geometry(Geometry,%s) NOT NULL', pgis, old.srid),
      pg_catalog.format('kind text NOT NULL, parcel_id text, face_id integer, detail text, geom %I.geometry', pgis)];
    src := ARRAY[
      'SELECT o.face_id, o.parcel_id, o.source_face_id, o.origin, o.postcodes, o.iteration, o.q, o.area, o.region_id, o.geom '
      'FROM _ppc_update_0_1_0.map_face o WHERE o.map OPERATOR(pg_catalog.=) $1 ORDER BY o.face_id',
      'SELECT o.edge_id, o.left_face, o.right_face, o.kind, o.geom '
      'FROM _ppc_update_0_1_0.map_edge o WHERE o.map OPERATOR(pg_catalog.=) $1 ORDER BY o.edge_id',
      'SELECT o.region_id, o.postcode, o.postcodes, o.n_faces, o.n_addressed, o.n_assigned, o.n_parts, o.q, o.area, o.geom '
      'FROM _ppc_update_0_1_0.map_region o WHERE o.map OPERATOR(pg_catalog.=) $1 ORDER BY o.region_id',
      'SELECT o.kind, o.parcel_id, o.face_id, o.detail, o.geom '
      'FROM _ppc_update_0_1_0.map_anomaly o WHERE o.map OPERATOR(pg_catalog.=) $1'];
    FOR k IN 1..4 LOOP
      EXECUTE pg_catalog.format('CREATE TABLE %s (%s)', q[k], cols[k]);
      EXECUTE pg_catalog.format('INSERT INTO %s %s', q[k], src[k]) USING old.name;
    END LOOP;
    EXECUTE pg_catalog.format('ALTER TABLE %s ADD PRIMARY KEY (face_id)', q[1]);
    EXECUTE pg_catalog.format('CREATE INDEX ON %s USING gist (geom)', q[1]);
    EXECUTE pg_catalog.format('ALTER TABLE %s ADD PRIMARY KEY (edge_id)', q[2]);
    EXECUTE pg_catalog.format('CREATE INDEX ON %s USING gist (geom)', q[2]);
    EXECUTE pg_catalog.format('ALTER TABLE %s ADD PRIMARY KEY (region_id)', q[3]);
    EXECUTE pg_catalog.format('CREATE INDEX ON %s USING gist (geom)', q[3]);
    EXECUTE pg_catalog.format('CREATE INDEX ON %s USING gin (postcodes)', q[3]);
    EXECUTE pg_catalog.format('ANALYZE %s, %s, %s, %s', q[1], q[2], q[3], q[4]);
    EXECUTE pg_catalog.format('CREATE TRIGGER ppc_rows_changed AFTER INSERT OR UPDATE OR DELETE OR TRUNCATE ON %s '
                              'FOR EACH STATEMENT EXECUTE FUNCTION %I._ppc_region_rows_changed()', q[3], nsp);
    FOR k IN 1..4 LOOP
      EXECUTE pg_catalog.format('COMMENT ON TABLE %s IS %L', q[k],
        pg_catalog.format('the %s of ppc map %s (build %s); see ppc.maps', kinds[k],
                          pg_catalog.quote_ident(nsp) OPERATOR(pg_catalog.||) '.' OPERATOR(pg_catalog.||) pg_catalog.quote_ident(v_name), v_id));
      EXECUTE pg_catalog.format('ALTER TABLE %s OWNER TO %I', q[k], (SELECT r.rolname FROM pg_catalog.pg_roles r WHERE r.oid OPERATOR(pg_catalog.=) v_owner));
      EXECUTE pg_catalog.format('GRANT SELECT ON %s TO PUBLIC', q[k]);
      -- not a member of the extension (this also forgets the GRANT as an
      -- initial privilege, so that pg_dump dumps it)
      EXECUTE pg_catalog.format('ALTER EXTENSION ppc DROP TABLE %s', q[k]);
    END LOOP;
    INSERT INTO ppc.map(id, name, face_table, edge_table, region_table, anomaly_table, srid, built_at, edges_table,
                        parcels_table, parameters, stats, q, rows_changed, extent)
    VALUES (v_id, v_name, q[1]::pg_catalog.regclass, q[2]::pg_catalog.regclass, q[3]::pg_catalog.regclass,
            q[4]::pg_catalog.regclass, old.srid, old.built_at, old.edges_table, old.parcels_table, old.parameters,
            old.stats, old.q, old.rows_changed, old.extent);
    IF v_owner OPERATOR(pg_catalog.<>) old.owner THEN
      RAISE WARNING 'ppc: map "%" belonged to a role that no longer exists (OID %): the extension''s owner owns it now',
        v_name, old.owner;
    END IF;
  END LOOP;
END
$post$;

-- 0.1.0's tables, without CASCADE: an object of the user's that depends
-- on one (a view on ppc.map_region, say) stops the update with an error
-- naming it; drop it, update, and make it again (ppc.map_region and the
-- like are views with the same columns in 0.2.0). ppc.culture_code leaves
-- the extension first, which takes it off the extension's configuration
-- tables (pg_extension.extconfig).
ALTER EXTENSION ppc DROP TABLE _ppc_update_0_1_0.culture_code;
DROP TABLE _ppc_update_0_1_0.culture_code, _ppc_update_0_1_0.map_face, _ppc_update_0_1_0.map_edge,
           _ppc_update_0_1_0.map_region, _ppc_update_0_1_0.map_anomaly, _ppc_update_0_1_0.map;
DROP SCHEMA _ppc_update_0_1_0;
