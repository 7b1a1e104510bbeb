-- ---- a map as a PostGIS topology (issue 20 item 4) ----
--
-- ppc_to_topology(map_name, topology_name, validate) makes a topology with
-- PostGIS's own schema (topology.CreateTopology): the map's faces as its
-- faces (same ids), its edges as its edges (same ids, same geometry and
-- direction, left_face/right_face as stored, the map's outside as the
-- universe face 0), a node at every end of an edge, and next_left_edge /
-- next_right_edge from the order of the edges around each node. A layer
-- <topology_name>.regions (region_id, postcode, postcodes, topogeom) holds
-- one areal TopoGeometry per region, made of the region's faces. With
-- validate (the default) topology.ValidateTopology must report nothing, or
-- the call fails and leaves nothing behind.
--
-- The edges around a node are ordered by the azimuth of their first
-- segment from it. On a planar map two edges never leave a node in the
-- same direction; if two azimuths are equal as doubles the order is
-- undecided and the call fails (no such case in any map of the tests).
-- The map's tables are read as untrusted rows: every edge must be a
-- LINESTRING of the map's SRID whose ends are distinct from their
-- neighbours, every face it names must be in the faces table (or 0), ids
-- must be positive and unique.

CREATE FUNCTION _ppc_to_topology(map_name text, topology_name name, validate boolean, caller_search_path text)
RETURNS integer
LANGUAGE plpgsql VOLATILE AS $$
DECLARE
  m record;
  t0 timestamptz := pg_catalog.clock_timestamp();
  t1 timestamptz;
  tv float8 := 0;
  topo_id integer;
  layer integer;
  n_nodes bigint;
  n_edges bigint;
  n_faces bigint;
  n_regions bigint;
  bad text;
  problems text;
  n_problems bigint;
  timings boolean;
  old_level text;
BEGIN
  IF topology_name IS NULL OR topology_name OPERATOR(pg_catalog.=) '' THEN
    RAISE EXCEPTION 'ppc: topology_name must be given'
      USING HINT = 'It names the topology and the schema PostGIS makes for it, e.g. ''town_topo''.',
            ERRCODE = 'invalid_parameter_value';
  END IF;
  IF validate IS NULL THEN
    RAISE EXCEPTION 'ppc: validate must be true or false, not NULL' USING ERRCODE = 'invalid_parameter_value';
  END IF;
  IF NOT EXISTS (SELECT 1 FROM pg_catalog.pg_extension WHERE extname OPERATOR(pg_catalog.=) 'postgis_topology') THEN
    RAISE EXCEPTION 'ppc: ppc_to_topology needs the extension postgis_topology'
      USING HINT = 'CREATE EXTENSION postgis_topology; (it comes with PostGIS, in the same package)',
            ERRCODE = 'feature_not_supported';
  END IF;
  -- PostGIS lets PUBLIC read its topology catalog but not add to it, and a
  -- topology is a schema of its own: say what is missing before any work
  IF NOT pg_catalog.has_table_privilege('topology.topology', 'INSERT')
     OR NOT pg_catalog.has_sequence_privilege('topology.topology_id_seq', 'USAGE')
     OR NOT pg_catalog.has_database_privilege(pg_catalog.current_database(), 'CREATE') THEN
    RAISE EXCEPTION 'ppc: role % may not create a topology here', pg_catalog.quote_ident(current_user::text)
      USING HINT = 'It needs CREATE on the database, INSERT on topology.topology and USAGE on topology.topology_id_seq (GRANT them, as the owner of postgis_topology).',
            ERRCODE = 'insufficient_privilege';
  END IF;
  SELECT mp.id, mp.srid, mp.face_table, mp.edge_table, mp.region_table INTO m
    FROM ppc.map mp WHERE mp.id OPERATOR(pg_catalog.=) @extschema@._ppc_map_id(map_name);
  IF NOT FOUND OR m.face_table IS NULL OR m.edge_table IS NULL OR m.region_table IS NULL THEN
    RAISE EXCEPTION 'ppc: map % has no tables', pg_catalog.quote_literal(map_name)
      USING HINT = 'Rebuild it with ppc_build_map.', ERRCODE = 'undefined_object';
  END IF;
  IF EXISTS (SELECT 1 FROM topology.topology t WHERE t.name OPERATOR(pg_catalog.=) topology_name::text)
     OR pg_catalog.to_regnamespace(pg_catalog.quote_ident(topology_name)) IS NOT NULL THEN
    RAISE EXCEPTION 'ppc: topology or schema % exists', pg_catalog.quote_ident(topology_name)
      USING HINT = pg_catalog.format('Choose another name, or drop it first: SELECT topology.DropTopology(%L);', topology_name),
            ERRCODE = 'duplicate_schema';
  END IF;

  -- the map's rows, checked (a hand-edited table is untrusted input)
  -- (a pg_temp table of an earlier call in this session that failed)
  IF pg_catalog.to_regclass('pg_temp._ppc_topo_edge') IS NOT NULL THEN DROP TABLE pg_temp._ppc_topo_edge; END IF;
  IF pg_catalog.to_regclass('pg_temp._ppc_topo_node') IS NOT NULL THEN DROP TABLE pg_temp._ppc_topo_node; END IF;
  IF pg_catalog.to_regclass('pg_temp._ppc_topo_end') IS NOT NULL THEN DROP TABLE pg_temp._ppc_topo_end; END IF;
  EXECUTE pg_catalog.format($q$
    CREATE TEMP TABLE _ppc_topo_edge AS
      SELECT e.edge_id, e.left_face, e.right_face, e.geom,
             ST_X(ST_StartPoint(e.geom)) AS sx, ST_Y(ST_StartPoint(e.geom)) AS sy,
             ST_X(ST_EndPoint(e.geom)) AS tx, ST_Y(ST_EndPoint(e.geom)) AS ty,
             ST_Azimuth(ST_PointN(e.geom, 1), ST_PointN(e.geom, 2)) AS az_out,
             ST_Azimuth(ST_PointN(e.geom, -1), ST_PointN(e.geom, -2)) AS az_in
        FROM %s e
        WHERE e.geom IS NOT NULL AND ST_GeometryType(e.geom) OPERATOR(pg_catalog.=) 'ST_LineString'
          AND ST_NPoints(e.geom) OPERATOR(pg_catalog.>=) 2$q$, m.edge_table);
  EXECUTE pg_catalog.format($q$
    SELECT pg_catalog.concat_ws('; ',
      CASE WHEN (SELECT pg_catalog.count(*) FROM %1$s) OPERATOR(pg_catalog.<>) (SELECT pg_catalog.count(*) FROM pg_temp._ppc_topo_edge)
           THEN 'an edge is NULL, not a LINESTRING or has fewer than 2 points' END,
      (SELECT 'edge ' || x.edge_id || ' has SRID ' || ST_SRID(x.geom) FROM pg_temp._ppc_topo_edge x
         WHERE ST_SRID(x.geom) OPERATOR(pg_catalog.<>) %3$s LIMIT 1),
      (SELECT 'edge ' || coalesce(x.edge_id::text, 'NULL') || ' has a NULL or non-positive id or face, or a repeated end point'
         FROM pg_temp._ppc_topo_edge x
         WHERE x.edge_id IS NULL OR x.edge_id OPERATOR(pg_catalog.<=) 0 OR x.left_face IS NULL OR x.right_face IS NULL
            OR x.left_face OPERATOR(pg_catalog.<) 0 OR x.right_face OPERATOR(pg_catalog.<) 0
            OR x.az_out IS NULL OR x.az_in IS NULL LIMIT 1),
      (SELECT 'edge id ' || x.edge_id || ' is repeated' FROM pg_temp._ppc_topo_edge x
         GROUP BY x.edge_id HAVING pg_catalog.count(*) OPERATOR(pg_catalog.>) 1 LIMIT 1),
      (SELECT 'face id ' || coalesce(f.face_id::text, 'NULL') || ' is NULL, not positive or repeated'
         FROM %2$s f
         WHERE f.face_id IS NULL OR f.face_id OPERATOR(pg_catalog.<=) 0
            OR (SELECT pg_catalog.count(*) FROM %2$s g WHERE g.face_id OPERATOR(pg_catalog.=) f.face_id) OPERATOR(pg_catalog.>) 1
         LIMIT 1),
      (SELECT 'edge ' || x.edge_id || ' names a face that is not in the map' FROM pg_temp._ppc_topo_edge x
         WHERE (x.left_face OPERATOR(pg_catalog.<>) 0 AND NOT EXISTS (SELECT 1 FROM %2$s f WHERE f.face_id OPERATOR(pg_catalog.=) x.left_face))
            OR (x.right_face OPERATOR(pg_catalog.<>) 0 AND NOT EXISTS (SELECT 1 FROM %2$s f WHERE f.face_id OPERATOR(pg_catalog.=) x.right_face))
         LIMIT 1))$q$, m.edge_table, m.face_table, m.srid) INTO bad;
  IF bad IS NOT NULL AND bad OPERATOR(pg_catalog.<>) '' THEN
    RAISE EXCEPTION 'ppc: map % cannot become a topology: %', pg_catalog.quote_literal(map_name), bad
      USING HINT = 'Its tables were changed after the build; rebuild it with ppc_build_map (ppc_validate lists what is wrong).',
            ERRCODE = 'data_corrupted';
  END IF;

  -- nodes: the distinct ends of edges, numbered by (x, y)
  CREATE TEMP TABLE _ppc_topo_node AS
    SELECT pg_catalog.row_number() OVER (ORDER BY p.x, p.y)::integer AS node_id, p.x, p.y
      FROM (SELECT sx AS x, sy AS y FROM pg_temp._ppc_topo_edge UNION SELECT tx, ty FROM pg_temp._ppc_topo_edge) p;
  CREATE INDEX ON pg_temp._ppc_topo_node (x, y);
  ANALYZE pg_temp._ppc_topo_node;
  -- each edge's two outgoing ends (+id from its start node, -id from its
  -- end node) and, in clockwise order around the node (azimuth ascending),
  -- the end after it
  CREATE TEMP TABLE _ppc_topo_end AS
    WITH ends AS (
      SELECT e.edge_id AS signed_id, n.node_id, e.az_out AS az
        FROM pg_temp._ppc_topo_edge e JOIN pg_temp._ppc_topo_node n
          ON n.x OPERATOR(pg_catalog.=) e.sx AND n.y OPERATOR(pg_catalog.=) e.sy
      UNION ALL
      SELECT -e.edge_id, n.node_id, e.az_in
        FROM pg_temp._ppc_topo_edge e JOIN pg_temp._ppc_topo_node n
          ON n.x OPERATOR(pg_catalog.=) e.tx AND n.y OPERATOR(pg_catalog.=) e.ty)
    SELECT signed_id, node_id, az,
           coalesce(pg_catalog.lead(signed_id) OVER w, pg_catalog.first_value(signed_id) OVER w) AS next_cw,
           pg_catalog.lead(az) OVER w AS next_az
      FROM ends WINDOW w AS (PARTITION BY node_id ORDER BY az, signed_id
                             ROWS BETWEEN UNBOUNDED PRECEDING AND UNBOUNDED FOLLOWING);
  SELECT 'node ' || x.node_id || ' has two edges leaving it at the same azimuth' INTO bad
    FROM pg_temp._ppc_topo_end x WHERE x.next_az OPERATOR(pg_catalog.=) x.az LIMIT 1;
  IF bad IS NOT NULL THEN
    RAISE EXCEPTION 'ppc: map % cannot become a topology: %', pg_catalog.quote_literal(map_name), bad
      USING HINT = 'Overlapping edges, or two directions that doubles cannot tell apart; ppc_validate lists overlaps.',
            ERRCODE = 'data_corrupted';
  END IF;
  CREATE UNIQUE INDEX ON pg_temp._ppc_topo_end (signed_id);
  ANALYZE pg_temp._ppc_topo_end;

  topo_id := topology.CreateTopology(topology_name::varchar, m.srid, 0::float8);

  -- a face's box: that of the edges around it (its shell's), not of its
  -- stored polygon (the topology is the edges')
  EXECUTE pg_catalog.format($q$
    INSERT INTO %I.face (face_id, mbr)
    SELECT f.face_id, b.mbr FROM %s f
      LEFT JOIN (SELECT x.fid, ST_Envelope(ST_Collect(x.geom)) AS mbr
                   FROM (SELECT e.left_face AS fid, e.geom FROM pg_temp._ppc_topo_edge e
                         UNION ALL SELECT e.right_face, e.geom FROM pg_temp._ppc_topo_edge e) x
                  GROUP BY x.fid) b ON b.fid OPERATOR(pg_catalog.=) f.face_id
     ORDER BY f.face_id$q$, topology_name, m.face_table);
  GET DIAGNOSTICS n_faces = ROW_COUNT;
  EXECUTE pg_catalog.format('INSERT INTO %I.node (node_id, containing_face, geom) '
                            'SELECT n.node_id, NULL, ST_SetSRID(ST_MakePoint(n.x, n.y), %s) FROM pg_temp._ppc_topo_node n ORDER BY n.node_id',
                            topology_name, m.srid);
  GET DIAGNOSTICS n_nodes = ROW_COUNT;
  -- next_left_edge: after the edge (start to end), the end that follows
  -- its reverse (-id) clockwise at its end node; next_right_edge: after the
  -- reverse (end to start), the end that follows +id at its start node
  EXECUTE pg_catalog.format($q$
    INSERT INTO %I.edge_data (edge_id, start_node, end_node, next_left_edge, abs_next_left_edge,
                              next_right_edge, abs_next_right_edge, left_face, right_face, geom)
    SELECT e.edge_id, s.node_id, t.node_id, t.next_cw, pg_catalog.abs(t.next_cw), s.next_cw, pg_catalog.abs(s.next_cw),
           e.left_face, e.right_face, e.geom
      FROM pg_temp._ppc_topo_edge e
      JOIN pg_temp._ppc_topo_end s ON s.signed_id OPERATOR(pg_catalog.=) e.edge_id
      JOIN pg_temp._ppc_topo_end t ON t.signed_id OPERATOR(pg_catalog.=) -e.edge_id
     ORDER BY e.edge_id$q$, topology_name);
  GET DIAGNOSTICS n_edges = ROW_COUNT;
  EXECUTE pg_catalog.format($q$SELECT pg_catalog.setval(%1$L, coalesce((SELECT pg_catalog.max(face_id) FROM %2$I.face), 0) + 1, false),
                                      pg_catalog.setval(%3$L, coalesce((SELECT pg_catalog.max(node_id) FROM %2$I.node), 0) + 1, false),
                                      pg_catalog.setval(%4$L, coalesce((SELECT pg_catalog.max(edge_id) FROM %2$I.edge_data), 0) + 1, false)$q$,
                            pg_catalog.format('%I.face_face_id_seq', topology_name), topology_name,
                            pg_catalog.format('%I.node_node_id_seq', topology_name),
                            pg_catalog.format('%I.edge_data_edge_id_seq', topology_name));

  -- the regions: a layer of areal TopoGeometries, one per region, of its faces
  EXECUTE pg_catalog.format('CREATE TABLE %I.regions (region_id integer PRIMARY KEY, postcode text, postcodes text[])',
                            topology_name);
  layer := topology.AddTopoGeometryColumn(topology_name::varchar, topology_name::varchar, 'regions'::varchar, 'topogeom'::varchar, 'POLYGON'::varchar);
  EXECUTE pg_catalog.format($q$
    INSERT INTO %1$I.relation (topogeo_id, layer_id, element_id, element_type)
    SELECT f.region_id, %2$s, f.face_id, 3 FROM %3$s f
     WHERE f.region_id IS NOT NULL AND EXISTS (SELECT 1 FROM %4$s r WHERE r.region_id OPERATOR(pg_catalog.=) f.region_id)
     ORDER BY f.region_id, f.face_id$q$, topology_name, layer, m.face_table, m.region_table);
  EXECUTE pg_catalog.format($q$
    INSERT INTO %1$I.regions (region_id, postcode, postcodes, topogeom)
    SELECT r.region_id, r.postcode, r.postcodes, ROW(%2$s, %3$s, r.region_id, 3)::topology.topogeometry FROM %4$s r
     WHERE r.region_id OPERATOR(pg_catalog.>) 0 ORDER BY r.region_id$q$, topology_name, topo_id, layer, m.region_table);
  GET DIAGNOSTICS n_regions = ROW_COUNT;
  EXECUTE pg_catalog.format('SELECT pg_catalog.setval(%L, coalesce((SELECT pg_catalog.max(region_id) FROM %I.regions), 0) + 1, false)',
                            pg_catalog.format('%I.topogeo_s_%s', topology_name, layer), topology_name);
  DROP TABLE pg_temp._ppc_topo_edge, pg_temp._ppc_topo_node, pg_temp._ppc_topo_end;
  EXECUTE pg_catalog.format('ANALYZE %1$I.node; ANALYZE %1$I.edge_data; ANALYZE %1$I.face; ANALYZE %1$I.relation; ANALYZE %1$I.regions',
                            topology_name);
  t1 := pg_catalog.clock_timestamp();

  IF validate THEN
    -- (without ValidateTopology's own progress notices)
    old_level := pg_catalog.current_setting('client_min_messages');
    PERFORM pg_catalog.set_config('client_min_messages', 'warning', true);
    SELECT pg_catalog.count(*), pg_catalog.string_agg(v.error || ' (' || v.id1 || coalesce(', ' || v.id2, '') || ')', '; ')
      INTO n_problems, problems
      FROM (SELECT * FROM topology.ValidateTopology(topology_name::varchar) LIMIT 1000) v;
    PERFORM pg_catalog.set_config('client_min_messages', old_level, true);
    IF n_problems OPERATOR(pg_catalog.>) 0 THEN
      RAISE EXCEPTION 'ppc: topology % of map % is not valid: % finding(s) of topology.ValidateTopology: %',
                      pg_catalog.quote_ident(topology_name), pg_catalog.quote_literal(map_name), n_problems,
                      pg_catalog.left(problems, 2000)
        USING HINT = 'Nothing was kept. The map''s tables may have been changed after the build: ppc_validate lists what is wrong; validate => false keeps the topology for inspection.',
              ERRCODE = 'data_corrupted';
    END IF;
    tv := pg_catalog.date_part('epoch', pg_catalog.clock_timestamp() OPERATOR(pg_catalog.-) t1);
  END IF;
  -- (seconds only with ppc.report_timings, as ppc's other progress notices)
  timings := pg_catalog.current_setting('ppc.report_timings', true) IS DISTINCT FROM 'off';
  RAISE NOTICE 'ppc: topology % (id %) of map %: % nodes, % edges, % faces, % regions%',
               pg_catalog.quote_ident(topology_name), topo_id, map_name, n_nodes, n_edges, n_faces, n_regions,
               CASE WHEN timings THEN ' in ' || pg_catalog.round(pg_catalog.date_part('epoch', t1 OPERATOR(pg_catalog.-) t0)::numeric, 2) || ' s'
                    ELSE '' END ||
               CASE WHEN NOT validate THEN ' (not validated)'
                    WHEN timings THEN '; topology.ValidateTopology found nothing in ' || pg_catalog.round(tv::numeric, 2) || ' s'
                    ELSE '; topology.ValidateTopology found nothing' END;
  IF validate THEN
    -- topology.ValidateTopology sets search_path with a plain SET and sets
    -- it back the same way, which outlives this function's own SET clause:
    -- the caller's search_path, as it was, is put back here (the last
    -- statement: from here on names would resolve through it)
    PERFORM pg_catalog.set_config('search_path', caller_search_path, false);
  END IF;
  RETURN topo_id;
END
$$;

CREATE FUNCTION ppc_to_topology(map_name text, topology_name name, validate boolean DEFAULT true)
RETURNS integer
LANGUAGE sql VOLATILE AS
$$ SELECT @extschema@._ppc_to_topology(@extschema@._ppc_qualify_map($1), $2, $3, pg_catalog.current_setting('search_path')) $$;
